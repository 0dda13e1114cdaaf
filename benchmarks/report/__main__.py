"""``python -m benchmarks.report``: write the report (see :mod:`benchmarks.report`)."""

from __future__ import annotations

import argparse
import pathlib

from benchmarks.report.readme_blocks import readme_is_current, write_report


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--results", type=pathlib.Path, default=pathlib.Path("results"), help="folder of the result files")
    parser.add_argument("--readme", type=pathlib.Path, default=pathlib.Path("README.md"), help="README whose headline block to update")
    parser.add_argument("--no-readme", action="store_true", help="leave the README alone")
    parser.add_argument("--check", action="store_true", help="fail if the README's headline differs (write nothing)")
    args = parser.parse_args(argv)
    if not args.results.is_dir():
        parser.error(f"no results folder {args.results}")
    if args.check:
        if not readme_is_current(args.results, args.readme):
            raise SystemExit(f"{args.readme}'s headline differs from {args.results}; run python -m benchmarks.report")
        print(f"{args.readme}'s headline matches {args.results}")
        return
    write_report(args.results, None if args.no_readme else args.readme)


if __name__ == "__main__":
    main()
