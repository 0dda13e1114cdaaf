"""Parameter checks shared by the dataclasses: clear errors instead of silent nonsense."""

from __future__ import annotations

import math
from collections.abc import Iterable


def require_positive(owner: object, names: Iterable[str], allow_zero: bool = False) -> None:
    """Raise ``ValueError`` unless each named attribute of ``owner`` is finite and > 0
    (>= 0 with ``allow_zero``)."""
    for name in names:
        value = getattr(owner, name)
        if not (math.isfinite(value) and (value >= 0.0 if allow_zero else value > 0.0)):
            kind = ">= 0" if allow_zero else "> 0"
            raise ValueError(f"{type(owner).__name__}.{name} must be finite and {kind}, got {value}")
