"""docs/results.md is generated: its tables are what the committed summaries
under docs/results/ give, and the report refuses what it cannot make."""

from pathlib import Path

import pytest

from reachrl.cli import main
from reachrl.paper import report

DOCS = Path(__file__).parent.parent / "docs"


def test_the_committed_tables_are_what_the_summaries_give():
    text = (DOCS / "results.md").read_text()
    assert report.render(text, report.load_summaries(DOCS / "results")) == text
    # every table is on the page
    for name in report.TABLES:
        assert f"<!-- report:{name} -->" in text


def test_render_replaces_only_the_marked_tables():
    summaries = report.load_summaries(DOCS / "results")
    page = "intro\n<!-- report:plate -->\nstale\n<!-- /report:plate -->\noutro 42\n"
    out = report.render(page, summaries)
    assert out.startswith("intro\n<!-- report:plate -->\n| plate centre") and out.endswith("<!-- /report:plate -->\noutro 42\n")
    assert "stale" not in out
    with pytest.raises(ValueError, match="unknown report table"):
        report.render("<!-- report:nope -->\n<!-- /report:nope -->", summaries)


def test_the_command_checks_and_writes(tmp_path, capsys):
    page = tmp_path / "r.md"
    page.write_text("<!-- report:fig7 -->\nold\n<!-- /report:fig7 -->\n")
    assert main(["report", str(DOCS / "results"), "--check", str(page)]) == 1
    assert main(["report", str(DOCS / "results"), "--write", str(page)]) == 0
    assert main(["report", str(DOCS / "results"), "--check", str(page)]) == 0
    assert main(["report", str(tmp_path / "none"), "--check", str(page)]) == 2
    assert "no summary" in capsys.readouterr().err
