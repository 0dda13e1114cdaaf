"""The energy tanks of a run, sampled once per env step (for the tank VIC's rows)."""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any


class TankTrace:
    """The energy tanks of a run, sampled once per env step: the lowest energy over the
    arms (J) and the smallest share of the scheduled variable force the tanks paid in the
    step's last tick (1: all of it). Empty under a controller without a tank."""

    def __init__(self) -> None:
        self.energy: list[float] = []
        self.scale: list[float] = []

    def sample(self, info: dict[str, Any]) -> None:
        arms = [v for v in info.values() if isinstance(v, dict) and "tank_energy" in v]
        if arms:
            self.energy.append(min(a["tank_energy"] for a in arms))
            self.scale.append(min(a["tank_scale"] for a in arms))

    @classmethod
    def pooled(cls, traces: Iterable[TankTrace]) -> TankTrace:
        """The samples of several runs as one trace."""
        pooled = cls()
        for trace in traces:
            pooled.energy += trace.energy
            pooled.scale += trace.scale
        return pooled

    def summary(self) -> dict[str, float]:
        """``tank_lowest_J``: the lowest sampled energy; ``tank_cut_share``: the share of
        steps in which a tank could not pay the whole variable force. NaN without a tank."""
        if not self.energy:
            return {"tank_lowest_J": float("nan"), "tank_cut_share": float("nan")}
        return {"tank_lowest_J": float(min(self.energy)), "tank_cut_share": float(sum(s < 1.0 for s in self.scale) / len(self.scale))}
