"""The command line every benchmark shares: ``--seeds``, ``--out``, ``--no-plot``, and how
a benchmark reports its diverged episodes and the file it wrote."""

from __future__ import annotations

import argparse
import pathlib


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


def print_failures_and_path(failures: list[str], path: pathlib.Path) -> None:
    for failure in failures:
        print("diverged:", failure)
    print(f"wrote {path}")
