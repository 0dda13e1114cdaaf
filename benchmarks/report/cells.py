"""The report's building blocks: a table, a section, and how a value becomes a cell
(numbers, means with their 95 % intervals, counts)."""

from __future__ import annotations

import html
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

from benchmarks.intervals import intervals_separate
from benchmarks.names import CONTROLLER_LABELS

Results = dict[str, dict[str, Any]]


@dataclass(frozen=True)
class Table:
    header: Sequence[str]
    rows: Sequence[Sequence[str]]


@dataclass(frozen=True)
class Section:
    """One benchmark's part of the report."""

    title: str
    source: str  # results/<source>.json
    record: dict[str, Any]
    tables: Sequence[Table]
    notes: str = ""
    images: Sequence[str] = field(default_factory=tuple)


def fmt(value: float, digits: int = 1) -> str:
    return "n/a" if value != value else f"{value:.{digits}f}"  # NaN: no sample (e.g. every episode dropped)


def mean_cell(stat: dict[str, float], digits: int = 1) -> str:
    """``mean [low, high]`` of a summarised quantity with its 95 % interval, or ``mean +-
    std`` for a result written before the intervals."""
    if "low" in stat:
        return interval_cell(stat, None, digits)
    return f"{fmt(stat['mean'], digits)} +- {fmt(stat['std'], digits)}"


def count_or_ratio(r: dict[str, Any], rate: str, count: str, n: str = "episodes") -> str:
    """A count with its 95 % interval where the result has one (``rate``), else ``k/n``."""
    return count_cell(r[rate], None) if rate in r else f"{r[count]}/{r[n]}"


def controllers_in(results: dict[str, Any]) -> list[str]:
    return [c for c in CONTROLLER_LABELS if c in results]


def any_cell(value: Any, digits: int) -> str:
    if isinstance(value, dict) and "rate" in value:
        return count_cell(value, None)
    if isinstance(value, dict) and "mean" in value:
        return mean_cell(value, digits)
    if isinstance(value, bool) or value is None:
        return {True: "yes", False: "no", None: "-"}[value]
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        return fmt(value, digits)
    return str(value)


def metric_table(rows: dict[str, dict[str, Any]], columns: Sequence[tuple[str, str, int]], first: str = "") -> Table:
    """One row per ``rows`` entry; ``columns`` are (key, header, digits) of its values."""
    header = [first, *(label for _, label, _ in columns)]
    return Table(header, [[name, *(any_cell(values.get(key), digits) for key, _, digits in columns)] for name, values in rows.items()])


def interval_cell(stat: dict[str, float] | None, reference: dict[str, float] | None, digits: int = 1) -> str:
    """``mean [low, high]`` of a 95 % interval (:mod:`benchmarks.intervals`), ``*`` where
    it separates from ``reference`` (the FIC's)."""
    if not stat:
        return "n/a"
    if not math.isfinite(stat.get("low", float("nan"))):
        return fmt(stat["mean"], digits)
    mark = "*" if reference is not None and stat is not reference and intervals_separate(stat, reference) else ""
    return f"{fmt(stat['mean'], digits)} [{fmt(stat['low'], digits)}, {fmt(stat['high'], digits)}]{mark}"


def count_cell(rate: dict[str, float], reference: dict[str, float] | None) -> str:
    """``k/n [low-high %]``: a count with its 95 % Wilson interval, ``*`` where it separates
    from ``reference`` (the FIC's)."""
    mark = "*" if reference is not None and rate is not reference and intervals_separate(rate, reference) else ""
    return f"{rate['count']}/{rate['n']} [{100 * rate['low']:.0f}-{100 * rate['high']:.0f} %]{mark}"


def markdown_table(table: Table) -> str:
    lines = ["| " + " | ".join(table.header) + " |", "|" + "---|" * len(table.header)]
    lines += ["| " + " | ".join(row) + " |" for row in table.rows]
    return "\n".join(lines)


def html_table(table: Table) -> str:
    head = "".join(f"<th>{html.escape(h)}</th>" for h in table.header)
    body = "".join("<tr>" + "".join(f"<td>{html.escape(c)}</td>" for c in row) + "</tr>" for row in table.rows)
    return f"<table><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>"
