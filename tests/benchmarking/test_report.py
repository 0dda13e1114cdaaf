"""The comparison report: built from the result files, and the README quotes its headline."""

from __future__ import annotations

import json
import pathlib
import shutil

import pytest

from benchmarks import report
from benchmarks.names import controller_label, rl_card_image
from run_tools.generated_blocks import replace_block

ROOT = pathlib.Path(__file__).resolve().parents[2]


def test_the_readme_headline_is_the_reports() -> None:
    """The README's headline table is generated from results/*.json
    (``python -m benchmarks.report``): a changed result without a regenerated README fails."""
    assert report.readme_is_current(ROOT / "results", ROOT / "README.md"), "run python -m benchmarks.report"


def test_report_has_every_main_job_section_with_its_command_and_the_paper(tmp_path: pathlib.Path) -> None:
    for path in (ROOT / "results").glob("*.json"):
        shutil.copy(path, tmp_path)
    readme = tmp_path / "README.md"
    readme.write_text(f"intro\n{report.HEADLINE_BEGIN}\nold\n{report.HEADLINE_END}\nrest\n")
    report.write_report(tmp_path, readme)
    markdown = (tmp_path / "report.md").read_text()
    for name in report.SECTIONS:
        command = json.loads((tmp_path / f"{name}.json").read_text())["command"]
        assert f"`{command}`" in markdown, name
    assert "| 15 / 3 |" in markdown  # the paper's Exp. 1 thrusts beside ours
    assert "<table>" in (tmp_path / "report.html").read_text()
    text = readme.read_text()
    assert text.startswith("intro\n") and text.endswith("rest\n") and "old" not in text and "| Exp. 1" in text


def test_the_envs_doc_gets_one_rl_card_per_env_with_its_learning_curve(tmp_path: pathlib.Path) -> None:
    """The per-env cards of docs/environments.md: a section per env of the card, its rows,
    its learning curve linked from the doc's folder; rewritten in place between the markers."""
    results = tmp_path / "results"
    results.mkdir()
    shutil.copy(ROOT / "results" / "rl_card.json", results)
    (tmp_path / "docs").mkdir()
    doc = tmp_path / report.ENVIRONMENTS_DOC
    doc.write_text(f"notes\n{report.RL_CARD_BY_ENV_BEGIN}\nold\n{report.RL_CARD_BY_ENV_END}\n")
    readme = tmp_path / "README.md"
    readme.write_text(f"{report.HEADLINE_BEGIN}\n{report.HEADLINE_END}\n")
    report.write_report(results, readme)
    text = doc.read_text()
    card = json.loads((results / "rl_card.json").read_text())
    assert text.startswith("notes\n") and "old" not in text
    for env_id, entry in card["envs"].items():
        assert f"### {env_id}" in text and f"](../results/{rl_card_image(env_id)})" in text
        assert all(f"| {name} |" in text for name in entry["operators"])
    assert report.readme_is_current(results, readme)
    doc.write_text(text.replace("| random |", "| someone |", 1))
    assert not report.readme_is_current(results, readme)


def test_missing_results_are_listed_and_a_readme_without_markers_is_refused(tmp_path: pathlib.Path) -> None:
    shutil.copy(ROOT / "results" / "drilling_exp1.json", tmp_path)
    markdown, _, table = report.build(tmp_path)
    assert "## Not run" in markdown and "`box_loading`" in markdown
    assert table.rows[0][0] == "Exp. 1 (wood, clamped)"
    with pytest.raises(ValueError, match="no generated block"):
        replace_block("no markers here", report.HEADLINE_BEGIN, report.HEADLINE_END, "block")


def test_tank_tables_list_only_runs_with_a_tank_and_variants_are_labelled() -> None:
    record = {
        "results": {
            "fic": {"tank_lowest_J": float("nan"), "tank_cut_share": float("nan")},
            "vic_tank": {"0.5 N m": {"tank_lowest_J": 0.25, "tank_cut_share": 0.1}},
        }
    }
    (table,) = report.tank_tables(record)
    assert [list(row) for row in table.rows] == [["VIC tank, 0.5 N m", "0.250", "10.0"]]
    assert report.tank_tables({"results": {"ic": {"tracking_error_mean_mm": 1.0}}}) == []
    assert controller_label("osc+tdpa") == "OSC matched + TDPA" and controller_label("ic") == "IC"
    assert controller_label("ic+tdpa_er") == "IC + TDPA-ER"
