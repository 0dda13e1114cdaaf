"""Which commit each result file ran at: what the results record and what the report reads
from them, on a purpose-built git history."""

from __future__ import annotations

import json
import pathlib
import subprocess

from benchmarks.report import build
from benchmarks.report.provenance import code_changes, provenance, reference_commit, result_commits
from run_tools.results_file import source_state


def _git(repo: pathlib.Path, *args: str) -> str:
    command = ["git", "-c", "user.name=t", "-c", "user.email=t@example.org", *args]
    return subprocess.run(command, cwd=repo, capture_output=True, text=True, check=True).stdout.strip()


def _commit(repo: pathlib.Path, files: dict[str, str]) -> str:
    for name, text in files.items():
        (repo / name).parent.mkdir(parents=True, exist_ok=True)
        (repo / name).write_text(text)
    _git(repo, "add", "-A")
    _git(repo, "commit", "-q", "-m", "change")
    return _git(repo, "rev-parse", "HEAD")


def _result(results: pathlib.Path, name: str, commit: str, date: str) -> None:
    record = {"command": f"python -m benchmarks.{name}", "date": date, "machine": {"commit": commit}}
    (results / f"{name}.json").parent.mkdir(parents=True, exist_ok=True)
    (results / f"{name}.json").write_text(json.dumps(record))


def _history(repo: pathlib.Path) -> tuple[str, str, str]:
    """Three commits: the first, one that changes only a doc and the report, one that
    changes an env."""
    _git(repo, "init", "-q")
    first = _commit(repo, {"telecoop_envs/task.py": "A = 1\n", "docs/notes.md": "a\n", "benchmarks/report/page.py": "P = 1\n"})
    docs_only = _commit(repo, {"docs/notes.md": "b\n", "benchmarks/report/page.py": "P = 2\n"})
    env_changed = _commit(repo, {"telecoop_envs/task.py": "A = 2\n"})
    return first, docs_only, env_changed


def test_the_report_flags_results_off_the_reference_whose_code_differs(tmp_path: pathlib.Path) -> None:
    first, docs_only, env_changed = _history(tmp_path)
    results = tmp_path / "results"
    _result(results, "main_job", docs_only, "2026-12-02 10:00:00")
    _result(results, "rl_card_runs/run0", docs_only, "2026-12-03 10:00:00")
    _result(results, "old", first, "2026-12-01 10:00:00")
    _result(results, "new", env_changed, "2026-12-04 10:00:00")
    _result(results, "lost", "0" * 40, "2026-12-05 10:00:00")
    _result(results, "quick/smoke", env_changed, "2026-12-06 10:00:00")  # smoke runs are not results
    records = result_commits(results)
    assert [r.path for r in records] == ["lost.json", "main_job.json", "new.json", "old.json", "rl_card_runs/run0.json"]
    assert reference_commit(records) == docs_only
    # docs and the report changed between the first commit and the reference: not code
    assert code_changes(first, docs_only, tmp_path) == {}
    assert code_changes(env_changed, docs_only, tmp_path) == {"telecoop_envs": 1}
    assert code_changes("0" * 40, docs_only, tmp_path) is None
    summary, table = provenance(records, results)
    rows = {row[0]: row for row in table.rows}
    assert next(iter(rows)) == f"`{docs_only[:8]}`" and rows[f"`{docs_only[:8]}`"][1] == "2"
    assert rows[f"`{docs_only[:8]}`"][3] == "(reference)"
    assert rows[f"`{first[:8]}`"][3] == "none"
    assert rows[f"`{env_changed[:8]}`"][3] == "**telecoop_envs (1)**"
    assert rows["`00000000`"][3] == "unknown: not in this history"
    assert summary.startswith("5 result files ran at 4 commits: 2 at the reference") and "and 2 at commits whose code differs" in summary


def test_one_commit_reads_as_one(tmp_path: pathlib.Path) -> None:
    _, docs_only, _ = _history(tmp_path)
    results = tmp_path / "results"
    for name in ("a", "b"):
        _result(results, name, docs_only, "2026-12-02 10:00:00")
    assert provenance(result_commits(results), results)[0] == f"All 2 result files ran at one commit, `{docs_only[:8]}`."


def test_a_result_records_the_uncommitted_code_it_ran_on_but_not_docs(tmp_path: pathlib.Path) -> None:
    _, _, env_changed = _history(tmp_path)
    assert source_state(tmp_path) == {"commit": env_changed, "uncommitted_code": []}
    (tmp_path / "telecoop_envs" / "task.py").write_text("A = 3\n")
    (tmp_path / "docs" / "notes.md").write_text("c\n")
    (tmp_path / "benchmarks" / "report" / "page.py").write_text("P = 3\n")
    assert source_state(tmp_path) == {"commit": env_changed, "uncommitted_code": ["telecoop_envs/task.py"]}
    assert source_state(tmp_path / "missing") == {"commit": None, "uncommitted_code": None}


def test_the_committed_report_ends_with_the_provenance_of_every_result() -> None:
    root = pathlib.Path(__file__).resolve().parents[2]
    markdown, page, _ = build(root / "results")
    section = markdown.split("## Which commit each result ran at", 1)[1]
    assert "(reference)" in section and "rl_card_runs/viapointreach-v1-fic-ppo-seed0" in section
    assert "Which commit each result ran at" in page
