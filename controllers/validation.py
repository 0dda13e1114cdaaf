"""Parameter checks shared by the dataclasses and env kwargs: clear errors instead of
silent nonsense."""

from __future__ import annotations

import math
from collections.abc import Iterable


def checked_positive(name: str, value: float, *, allow_zero: bool = False) -> float:
    """``value`` as a float; ``ValueError`` naming ``name`` unless it is finite and > 0
    (>= 0 with ``allow_zero``)."""
    try:
        number = float(value)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be a number, got {value!r}") from exc
    if not (math.isfinite(number) and (number >= 0.0 if allow_zero else number > 0.0)):
        kind = ">= 0" if allow_zero else "> 0"
        raise ValueError(f"{name} must be finite and {kind}, got {value}")
    return number


def require_positive(owner: object, names: Iterable[str], allow_zero: bool = False) -> None:
    """Raise ``ValueError`` unless each named attribute of ``owner`` is finite and > 0
    (>= 0 with ``allow_zero``)."""
    for name in names:
        checked_positive(f"{type(owner).__name__}.{name}", getattr(owner, name), allow_zero=allow_zero)
