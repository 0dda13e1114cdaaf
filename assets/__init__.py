"""MJCF assets of the TeleCoop scene: props (table) and flange tools (Dremel, pad)."""

from __future__ import annotations

import pathlib

ASSET_DIR = pathlib.Path(__file__).resolve().parent


def path(relative: str) -> pathlib.Path:
    """Absolute path of an asset file, e.g. ``path("tools/dremel.xml")``."""
    full = ASSET_DIR / relative
    if not full.is_file():
        raise FileNotFoundError(f"no TeleCoop asset {relative!r} under {ASSET_DIR}")
    return full
