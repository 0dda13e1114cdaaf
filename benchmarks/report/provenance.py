"""Which commit each result file ran at, and what code changed between those commits.

Every result file records the commit its process's code came from (``machine.commit``,
:mod:`run_tools.results_file`) and, from 0.26.0, the tracked code files that differed from
that commit (``machine.uncommitted_code``). The report groups the files by commit and reads
the rest against the *reference commit*, the one most files ran at: a file at another
commit is flagged, with the code folders (:data:`~run_tools.results_file.CODE_PATHSPEC`)
that changed between its commit and the reference. A file whose commit differs but whose
code did not change (the RL card, made run by run over sessions while only docs and the
report moved) still reproduces at the reference; one whose code changed may not, to the
digit. A change anywhere in a folder counts (a new benchmark module too), so the flag is
conservative: it says where to look, not that a number moved.

Only git is asked, and only about commits the files name: the section is the same whoever
generates it from the same history. Where git or a commit is missing (a shallow clone) the
changes read "unknown".
"""

from __future__ import annotations

import collections
import json
import pathlib
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from benchmarks.report.cells import Table
from run_tools.results_file import CODE_PATHSPEC, git

SHORT = 8  # hex digits of a commit shown


@dataclass(frozen=True)
class ResultCommit:
    """One result file's provenance."""

    path: str  # relative to the results folder
    commit: str | None  # None: the file did not record one
    date: str
    uncommitted_code: tuple[str, ...] | None  # None: not recorded (files before 0.26.0)


def result_commits(results_dir: pathlib.Path) -> list[ResultCommit]:
    """Every result file under ``results_dir`` (sub-folders too; ``quick/``, the smoke
    runs, left out), by path."""
    found = []
    for path in sorted(results_dir.rglob("*.json")):
        relative = path.relative_to(results_dir)
        if relative.parts[0] == "quick":
            continue
        record = json.loads(path.read_text())
        if not (isinstance(record, dict) and "command" in record and "machine" in record):
            continue
        machine: dict[str, Any] = record["machine"]
        uncommitted = machine.get("uncommitted_code")
        found.append(
            ResultCommit(
                path=relative.as_posix(),
                commit=machine.get("commit"),
                date=str(record.get("date", "?")),
                uncommitted_code=None if uncommitted is None else tuple(uncommitted),
            )
        )
    return found


def reference_commit(records: Sequence[ResultCommit]) -> str | None:
    """The commit most files ran at (of those tied, the one with the latest file)."""
    counts = collections.Counter(r.commit for r in records if r.commit)
    if not counts:
        return None
    latest = {c: max(r.date for r in records if r.commit == c) for c in counts}
    return max(counts, key=lambda c: (counts[c], latest[c]))


def code_changes(a: str, b: str, repo: pathlib.Path) -> dict[str, int] | None:
    """The top-level code folders (:data:`~run_tools.results_file.CODE_PATHSPEC`) with files
    that differ between commits ``a`` and ``b`` in the git repository ``repo``, with how
    many (None where git cannot tell: no git, or a commit not in this clone's history)."""
    names = git("diff", "--name-only", a, b, "--", *CODE_PATHSPEC, repo=repo, timeout_s=30.0)
    if names is None:
        return None
    return dict(sorted(collections.Counter(line.split("/")[0] for line in names.splitlines() if line).items()))


def _changes_cell(commit: str | None, reference: str | None, changed: dict[str, int] | None) -> str:
    if commit is None or reference is None:
        return "unknown: no commit recorded"
    if commit == reference:
        return "(reference)"
    if changed is None:
        return "unknown: not in this history"
    return "none" if not changed else "**" + ", ".join(f"{folder} ({n})" for folder, n in changed.items()) + "**"


def _uncommitted_cell(group: Sequence[ResultCommit]) -> str:
    recorded = [r for r in group if r.uncommitted_code is not None]
    dirty = sorted({p for r in recorded for p in r.uncommitted_code or ()})
    if dirty:
        return f"**{len(dirty)} files** ({', '.join(dirty[:3])}{', ...' if len(dirty) > 3 else ''})"
    if not recorded:
        return "not recorded"
    return "none" if len(recorded) == len(group) else f"none in {len(recorded)}, not recorded in {len(group) - len(recorded)}"


def provenance(records: Sequence[ResultCommit], repo: pathlib.Path) -> tuple[str, Table]:
    """The report's section on ``records`` (git asked once per commit, in ``repo``): a
    sentence (how many files at how many commits, and how many of those off the reference
    ran on code that differs from it) and one row per commit, the reference first, then by
    date: the files at it, when they ran, the code folders with files that differ between
    it and the reference (how many), and the code that was uncommitted when they ran."""
    reference = reference_commit(records)
    groups: dict[str | None, list[ResultCommit]] = collections.defaultdict(list)
    for r in records:
        groups[r.commit].append(r)
    changes: dict[str | None, dict[str, int] | None] = {
        c: code_changes(c, reference, repo) for c in groups if c is not None and reference is not None and c != reference
    }
    order = sorted(groups, key=lambda c: (c != reference, min(r.date for r in groups[c])))
    rows = []
    for commit in order:
        group = groups[commit]
        dates = sorted(r.date[:10] for r in group)
        rows.append(
            [
                "none" if commit is None else f"`{commit[:SHORT]}`",
                str(len(group)),
                dates[0] if dates[0] == dates[-1] else f"{dates[0]} to {dates[-1]}",
                _changes_cell(commit, reference, changes.get(commit)),
                _uncommitted_cell(group),
                ", ".join(r.path.removesuffix(".json") for r in group),
            ]
        )
    table = Table(["commit", "files", "ran", "code changed from the reference", "uncommitted code", "files"], rows)
    shown = f"`{(reference or 'none')[:SHORT]}`"
    if len(groups) == 1:
        return f"All {len(records)} result files ran at one commit, {shown}.", table
    off = sum(len(g) for c, g in groups.items() if c != reference and changes.get(c) != {})  # unknown counts as differing
    summary = (
        f"{len(records)} result files ran at {len(groups)} commits: {len(groups.get(reference, []))} at the reference "
        f"{shown} (the most files'), and {off} at commits whose code differs from it "
        "(flagged in bold below: those may not reproduce at the reference to the digit)."
    )
    return summary, table
