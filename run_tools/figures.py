"""Figures of a run, written as PNG files (matplotlib, imported when a figure is saved)."""

from __future__ import annotations

import pathlib
from typing import Any


def save_figure(fig: Any, path: pathlib.Path) -> None:
    """Lay out, write and close a matplotlib figure."""
    import matplotlib.pyplot as plt

    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
