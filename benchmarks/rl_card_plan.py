"""What the RL card at its real budget still needs: every run it asks for that has no record.

    python -m benchmarks.rl_card_plan [--records results/rl_card_runs]

The card (learnable tasks, its item 5): PPO for :data:`PPO_STEPS` env steps on every v1 env
under FIC, SAC for :data:`SAC_STEPS` on ViaPointReach and the three drilling envs, and PPO
under the IC and the compliance-matched OSC on ViaPointReach and DrillWood, each at
:data:`SEEDS`; and, for every env and controller a run uses, the random and scripted
baselines on the report seeds. Prints the runs done, the commands of the missing ones, one
per line (each a pure function of its arguments, so any order and any machine), and their
cost in core-hours at the speeds the records measured (:data:`NOMINAL_STEPS_PER_S` where an
algorithm has no record yet).
"""

from __future__ import annotations

import argparse
import pathlib
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Any

from benchmarks.rl_card_curves import load_records

PPO_STEPS = 1_000_000
SAC_STEPS = 300_000
SEEDS = (0, 1, 2)
PPO_ENVS = (
    "TeleCoop/ViaPointReach-v1", "TeleCoop/DrillWood-v1", "TeleCoop/DrillPLA-v1", "TeleCoop/DrillCarton-v1",
    "TeleCoop/GuidedDrill-v1", "TeleCoop/HumanHeldDrill-v1", "TeleCoop/BoxLoading-v1",
)  # fmt: skip
SAC_ENVS = PPO_ENVS[:4]
CONTROLLER_ENVS = PPO_ENVS[:2]  # PPO under every controller of CONTROLLER_COMPARISON too
CONTROLLER_COMPARISON = ("ic", "osc")
BASELINES = ("random", "scripted")
# env steps per second of one training run on one core, where no record measured one yet
# (the rl-card tables on ViaPointReach-v1, measured on the 2-core reference machine, 0.23.0)
NOMINAL_STEPS_PER_S = {"ppo": 116.0, "sac": 28.0}


@dataclass(frozen=True)
class PlannedRun:
    """One record the card asks for: a training run (``algo``), or a baseline (``operator``)."""

    env_id: str
    controller: str
    algo: str | None = None
    seed: int | None = None
    timesteps: int | None = None
    operator: str | None = None

    @property
    def command(self) -> str:
        """The command that makes its record."""
        head = f"python -m benchmarks.rl_card_run --env {self.env_id} --controller {self.controller}"
        if self.operator is not None:
            return f"{head} --baseline {self.operator}"
        return f"{head} --algo {self.algo} --seed {self.seed} --timesteps {self.timesteps}"


def card_plan() -> list[PlannedRun]:
    """Every record of the card, baselines first."""
    training = [PlannedRun(e, "fic", "ppo", s, PPO_STEPS) for e in PPO_ENVS for s in SEEDS]
    training += [PlannedRun(e, "fic", "sac", s, SAC_STEPS) for e in SAC_ENVS for s in SEEDS]
    training += [PlannedRun(e, c, "ppo", s, PPO_STEPS) for c in CONTROLLER_COMPARISON for e in CONTROLLER_ENVS for s in SEEDS]
    pairs = dict.fromkeys((run.env_id, run.controller) for run in training)
    return [PlannedRun(e, c, operator=o) for e, c in pairs for o in BASELINES] + training


def recorded(record: dict[str, Any]) -> PlannedRun | None:
    """The planned run a card record is (None for a record of something else: a variant,
    or a run at another budget)."""
    if "config" not in record:
        return PlannedRun(record["env_id"], record["controller"], operator=record["operator"])
    if record.get("variant", "card") != "card":
        return None
    config = record["config"]
    steps = int(record.get("env_steps", config["hyperparams"]["n_timesteps"]))
    return PlannedRun(config["env_id"], config["env_kwargs"]["controller"], config["algo"], config["seed"], steps)


def missing(records: Iterable[dict[str, Any]]) -> list[PlannedRun]:
    """The card's runs without a record among ``records``, in :func:`card_plan`'s order."""
    done = {recorded(r) for r in records}
    return [run for run in card_plan() if run not in done]


def core_hours(runs: Sequence[PlannedRun], records: Sequence[dict[str, Any]]) -> float:
    """The training runs' cost on one core each, at the speed the records measured per
    algorithm (their mean; :data:`NOMINAL_STEPS_PER_S` where none did)."""
    speeds: dict[str, list[float]] = {}
    for record in records:
        if "config" in record and "env_steps_per_s" in record:
            speeds.setdefault(record["config"]["algo"], []).append(float(record["env_steps_per_s"]))
    seconds = 0.0
    for run in runs:
        if run.algo is not None and run.timesteps is not None:
            measured = speeds.get(run.algo)
            seconds += run.timesteps / (sum(measured) / len(measured) if measured else NOMINAL_STEPS_PER_S[run.algo])
    return seconds / 3600.0


def main(argv: list[str] | None = None) -> list[PlannedRun]:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--records", type=pathlib.Path, default=pathlib.Path("results/rl_card_runs"), help="the card's records")
    args = parser.parse_args(argv)
    records = load_records(args.records) if args.records.is_dir() else []
    todo, plan = missing(records), card_plan()
    print(f"{len(plan) - len(todo)} of {len(plan)} records done; missing, about {core_hours(todo, records):.0f} core-hours of training:")
    for run in todo:
        print(run.command)
    return todo


if __name__ == "__main__":
    main()
