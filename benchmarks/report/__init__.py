"""One comparison report from the benchmarks' results: ``results/report.md`` and ``.html``.

Every benchmark writes ``results/<name>.json`` with the command that reproduces it and
the machine it ran on; this package reads them and lays out, for each benchmark of the
main job, its tables with the paper's number beside ours, its plot, its command and when
and where it ran, then an index of every other result file and the commit each file ran
at. The headline table (one row per experiment) also goes into the README between the
``report-headline`` markers, so the README quotes the report instead of keeping numbers of its own
(``tests/test_report.py`` fails when they drift).

    python -m benchmarks.report [--results results] [--readme README.md | --no-readme] [--check]

The main job (``python -m benchmarks.fic_vs_ic``) writes the report into its output folder
when it ends; ``make bench`` and ``telecoop compare`` then update the README's headline. A
missing result file leaves its section out (the report says so); nothing here runs a
simulation.

One job per module: :mod:`~benchmarks.report.cells` (tables, sections, how a value
becomes a cell), :mod:`~benchmarks.report.main_job` and
:mod:`~benchmarks.report.other_benchmarks` (each benchmark's section),
:mod:`~benchmarks.report.headline` (the headline measures),
:mod:`~benchmarks.report.provenance` (which commit each result ran at),
:mod:`~benchmarks.report.documents` (Markdown and HTML) and
:mod:`~benchmarks.report.readme_blocks` (the generated blocks of the README and the envs'
doc, and writing the report).
"""

from benchmarks.report.documents import build, load_results
from benchmarks.report.headline import Measure, headline, headline_measures
from benchmarks.report.main_job import SECTIONS
from benchmarks.report.other_benchmarks import MORE_SECTIONS, tank_tables
from benchmarks.report.readme_blocks import (
    ENVIRONMENTS_DOC,
    HEADLINE_BEGIN,
    HEADLINE_END,
    RL_CARD_BY_ENV_BEGIN,
    RL_CARD_BY_ENV_END,
    readme_is_current,
    write_report,
)

__all__ = [
    "ENVIRONMENTS_DOC",
    "HEADLINE_BEGIN",
    "HEADLINE_END",
    "MORE_SECTIONS",
    "RL_CARD_BY_ENV_BEGIN",
    "RL_CARD_BY_ENV_END",
    "SECTIONS",
    "Measure",
    "build",
    "headline",
    "headline_measures",
    "load_results",
    "readme_is_current",
    "tank_tables",
    "write_report",
]
