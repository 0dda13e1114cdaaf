"""Observation layouts: one ordered list of named fields, served flat or as a Dict.

``obs_mode="flat"`` concatenates the fields in order into one float64 Box; the slice of
each field is in ``ObservationLayout.slices`` (and in the README). ``obs_mode="dict"``
returns a ``gymnasium.spaces.Dict`` with the same names and shapes.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np

OBS_MODES = ("flat", "dict")

# An observation in either mode: one flat vector, or named fields.
Observation = np.ndarray | dict[str, np.ndarray]


@dataclass(frozen=True)
class ObservationField:
    """One named observation entry: ``size`` floats, documented in ``doc`` (units, frame)."""

    name: str
    size: int
    doc: str


class ObservationLayout:
    """Named, ordered observation fields (each a 1-D float vector)."""

    def __init__(self, fields: Sequence[ObservationField], mode: str) -> None:
        if mode not in OBS_MODES:
            raise ValueError(f"unknown obs_mode {mode!r}; choose one of {OBS_MODES}")
        names = [f.name for f in fields]
        if len(set(names)) != len(names):
            raise ValueError(f"duplicate observation field names in {names}")
        self.fields = tuple(fields)
        self.mode = mode
        self.slices: dict[str, slice] = {}
        start = 0
        for f in self.fields:
            self.slices[f.name] = slice(start, start + f.size)
            start += f.size
        self.size = start

    def space(self) -> gym.Space:
        if self.mode == "flat":
            return gym.spaces.Box(-np.inf, np.inf, shape=(self.size,), dtype=np.float64)
        return gym.spaces.Dict({f.name: gym.spaces.Box(-np.inf, np.inf, shape=(f.size,), dtype=np.float64) for f in self.fields})

    def build(self, values: dict[str, np.ndarray]) -> Observation:
        """Assemble an observation from per-field values (any array-likes of the right size)."""
        if self.mode == "flat":
            out = np.empty(self.size)
            self.write(out, {f.name: values[f.name] for f in self.fields})
            return out
        return {f.name: np.asarray(values[f.name], dtype=np.float64).reshape(f.size).copy() for f in self.fields}

    def write(self, out: np.ndarray, values: dict[str, Any]) -> None:
        """Write the given fields' values into their slices of the flat vector ``out`` (the
        other entries are left as they are)."""
        for name, value in values.items():
            out[self.slices[name]] = value

    def describe(self) -> str:
        """One line per field: flat indices, name, size and meaning."""
        return "\n".join(f"{self.slices[f.name].start:3d}-{self.slices[f.name].stop - 1:3d}  {f.name}: {f.doc}" for f in self.fields)

    def unpack(self, flat: np.ndarray) -> dict[str, np.ndarray]:
        """Per-field views of a flat observation vector."""
        return {name: flat[sl] for name, sl in self.slices.items()}

    def get(self, observation: Observation, name: str) -> np.ndarray:
        """Read one field back out of an observation of either mode."""
        if isinstance(observation, dict):
            return np.asarray(observation[name])
        return np.asarray(observation)[self.slices[name]]
