"""Input and force-feedback devices for a person at the master.

Each device meets :class:`telecoop_envs.teleop.person_at_device.MasterSource` (``read()``
once per simulation tick, ``send_feedback(wrench)`` where it has motors, ``renders_force``)
and has ``connect()`` and ``close()``; a device with motors may have ``safe_stop()`` (its
own safe state: forces off, brakes on where it has them) and ``resume()``, which the
master's station calls when the replica goes silent and comes back. Pass one as
``HapticConfig(person=device)`` in haptic mode, or by name with :func:`make_device`:

- ``keyboard``: keys in MuJoCo's viewer move a virtual handle (:mod:`telecoop.devices.keyboard`;
  at the master's station, the same keys typed into its terminal:
  :mod:`telecoop.devices.terminal_keys`);
- ``mouse``: a handle in MuJoCo's viewer, dragged with the mouse (:mod:`telecoop.devices.mouse`);
- ``spacemouse``: a 3Dconnexion SpaceMouse through pyspacemouse, a 6-DoF rate device
  (:mod:`telecoop.devices.spacemouse`);
- ``scripted``: a pose trajectory played back, recording what it is sent; the test
  double of a force-feedback device (:mod:`telecoop.devices.scripted`);
- ``haply``: a Haply Inverse3 (position and force, 3 DoF) through Haply's API
  (:mod:`telecoop.devices.haply`);
- ``forcedimension``: a Force Dimension device (Sigma.7, Omega...) through the vendor's
  Python bindings, ``forcedimension-core`` (:mod:`telecoop.devices.forcedimension`).

No device SDK is imported until its device is made, and a missing SDK or device is a
clear error naming the extra to install or what to check.
"""

from __future__ import annotations

import inspect
from collections.abc import Callable
from typing import Any

from telecoop.devices.forcedimension import ForceDimensionDevice
from telecoop.devices.haply import HaplyInverse3Device
from telecoop.devices.keyboard import KeyboardDevice
from telecoop.devices.mouse import MouseDevice
from telecoop.devices.scripted import ScriptedDevice
from telecoop.devices.spacemouse import SpaceMouseDevice

DEVICES: dict[str, Callable[..., Any]] = {
    "keyboard": KeyboardDevice,
    "mouse": MouseDevice,
    "scripted": ScriptedDevice,
    "spacemouse": SpaceMouseDevice,
    "forcedimension": ForceDimensionDevice,
    "haply": HaplyInverse3Device,
}


def _key_table(name: str) -> tuple[str, list[str]] | None:
    """The key table in device ``name``'s module docstring: its top border and its rows
    (the lines between the borders), or None for a device without one."""
    if name not in DEVICES:
        raise ValueError(f"unknown device {name!r}; choose one of {sorted(DEVICES)}")
    lines = (inspect.getdoc(inspect.getmodule(DEVICES[name])) or "").splitlines()
    borders = [i for i, line in enumerate(lines) if line.startswith("==")]
    return (lines[borders[0]], lines[borders[0] + 1 : borders[1]]) if len(borders) >= 2 else None


def key_help(name: str) -> str | None:
    """The key table of device ``name`` as its docstring lays it out (the keyboard's and
    the mouse's), or None for a device without one."""
    table = _key_table(name)
    return None if table is None else "\n".join(table[1])


def key_rows(name: str) -> list[tuple[str, str]]:
    """The key table of device ``name`` as (keys, what they do) rows, a row continued on the
    next line joined to it; empty for a device without one."""
    table = _key_table(name)
    if table is None:
        return []
    border, lines = table
    column = len(border) - len(border.split(maxsplit=1)[1])  # where the second column starts
    rows: list[tuple[str, str]] = []
    for line in lines:
        keys, action = line[:column].strip(), line[column:].strip()
        if keys or not rows:
            rows.append((keys, action))
        else:
            rows[-1] = (rows[-1][0], f"{rows[-1][1]} {action}")
    return rows


def make_device(name: str, **kwargs: Any) -> Any:
    """The device called ``name`` (of :data:`DEVICES`), made with ``kwargs`` and connected."""
    if name not in DEVICES:
        raise ValueError(f"unknown device {name!r}; choose one of {sorted(DEVICES)}")
    device = DEVICES[name](**kwargs)
    device.connect()
    return device


__all__ = [
    "DEVICES",
    "ForceDimensionDevice",
    "HaplyInverse3Device",
    "KeyboardDevice",
    "MouseDevice",
    "ScriptedDevice",
    "SpaceMouseDevice",
    "key_help",
    "key_rows",
    "make_device",
]
