"""Where benchmarks write: ``results/<name>.json`` (and PNG plots) under a chosen folder."""

from __future__ import annotations

import argparse
import json
import pathlib
import platform
import sys
import time
from typing import Any


def write_json(folder: pathlib.Path, name: str, payload: dict[str, Any], command: str) -> pathlib.Path:
    """Write ``payload`` with the command that reproduces it and the machine it ran on."""
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / f"{name}.json"
    record = {
        "command": command,
        "date": time.strftime("%Y-%m-%d %H:%M:%S"),
        "machine": {"python": sys.version.split()[0], "platform": platform.platform(), "processor": platform.processor()},
        **payload,
    }
    path.write_text(json.dumps(record, indent=2))
    return path


def benchmark_parser(doc: str, default_seeds: int, seeds_help: str) -> argparse.ArgumentParser:
    """The arguments every benchmark takes: ``--seeds``, ``--out``, ``--no-plot``."""
    parser = argparse.ArgumentParser(description=doc, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--seeds", type=int, default=default_seeds, help=seeds_help)
    parser.add_argument("--out", type=pathlib.Path, default=pathlib.Path("results"), help="output folder")
    parser.add_argument("--no-plot", action="store_true", help="skip the PNG (no matplotlib needed)")
    return parser


def parse_benchmark_args(parser: argparse.ArgumentParser, argv: list[str] | None) -> argparse.Namespace:
    args = parser.parse_args(argv)
    if args.seeds < 1:
        parser.error("--seeds must be >= 1")
    return args


def save_figure(fig: Any, path: pathlib.Path) -> None:
    """Lay out, write and close a matplotlib figure."""
    import matplotlib.pyplot as plt

    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def print_failures_and_path(failures: list[str], path: pathlib.Path) -> None:
    for failure in failures:
        print("diverged:", failure)
    print(f"wrote {path}")
