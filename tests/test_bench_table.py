"""Tests of carefulness.bench.table: the README's benchmark table is the committed bench JSON, rendered."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest

from carefulness.bench.table import END, START, render, update_readme
from carefulness.errors import CarefulnessError

REPO = Path(__file__).resolve().parents[1]
RESULTS = REPO / "bench" / "results"


def test_the_readme_table_is_generated_from_the_committed_json():
    # `carefulness bench table` rewrites it; a figure typed into the README, or a JSON file changed
    # without regenerating the table, fails here.
    assert update_readme(REPO / "README.md", RESULTS, check=True), "run `carefulness bench table`"


def test_the_committed_json_names_its_machine_and_baselines():
    for name in ("controller", "replay", "workflow"):
        d = json.loads((RESULTS / f"{name}.json").read_text(encoding="utf-8"))
        assert d["machine"]["cores"] and d["machine"]["cpu"] and d["machine"]["date_utc"]
    c = json.loads((RESULTS / "controller.json").read_text(encoding="utf-8"))
    assert c["control_step"]["mj_step_median_us"] > 0  # the in-run baseline is there


def test_a_changed_figure_changes_the_table(tmp_path):
    folder = tmp_path / "results"
    shutil.copytree(RESULTS, folder)
    readme = tmp_path / "README.md"
    readme.write_text(f"intro\n{START}\nold table\n{END}\nrest\n", encoding="utf-8")
    assert not update_readme(readme, folder, check=True)
    assert update_readme(readme, folder)
    assert update_readme(readme, folder, check=True)
    text = readme.read_text(encoding="utf-8")
    assert text.startswith("intro\n") and text.endswith("rest\n") and "old table" not in text
    d = json.loads((folder / "controller.json").read_text(encoding="utf-8"))
    d["control_step"]["control_step_median_us"] = 12345.6
    (folder / "controller.json").write_text(json.dumps(d), encoding="utf-8")
    assert not update_readme(readme, folder, check=True)
    assert "12345.6 us" in render(folder)


def test_missing_markers_or_json_are_errors(tmp_path):
    (tmp_path / "README.md").write_text("no markers\n", encoding="utf-8")
    with pytest.raises(CarefulnessError, match="markers"):
        update_readme(tmp_path / "README.md", RESULTS)
    with pytest.raises(CarefulnessError, match="no bench JSON"):
        render(tmp_path)
    (tmp_path / "controller.json").write_text("{}", encoding="utf-8")
    with pytest.raises(CarefulnessError, match="controller.json"):
        render(tmp_path)
