"""Tests of carefulness.figures.beliefs: Fig. 5, Fig. 6 and the anticipation figure, deterministic files."""

from __future__ import annotations

import itertools
from pathlib import Path

import polars as pl
import pytest

from _predictions import anticipation_frame, make_pred, make_small_replays, small_anticipation
from carefulness.figures.beliefs import anticipation_figure, confusion_figure, fig5
from carefulness.figures.style import SYNTHETIC_MARK
from carefulness.report import scores


@pytest.fixture()
def pred() -> pl.DataFrame:
    return make_pred()


@pytest.fixture()
def small_replays() -> tuple[dict, pl.DataFrame]:
    return make_small_replays()


def test_anticipation_figure_with_no_trials(tmp_path: Path) -> None:
    anticipation_figure(scores.curve(anticipation_frame([])), tmp_path / "a", False)
    assert (tmp_path / "a.png").is_file()


def _write_all(pred, replays, out: Path, synthetic: bool) -> list[Path]:
    confusion_figure(pred, out / "fig6", synthetic)
    fig5(replays, pred, out / "fig5", synthetic)
    anticipation_figure(scores.curve(small_anticipation()), out / "anticipation", synthetic)
    return [out / f"{stem}.{ext}" for stem, ext in itertools.product(("fig6", "fig5", "anticipation"), ("png", "svg"))]


def test_figures_png_svg_and_deterministic(small_replays, pred: pl.DataFrame, tmp_path: Path) -> None:
    replays, p = small_replays
    both = pl.concat([p, pred])
    a = _write_all(both, replays, tmp_path / "a", True)
    b = _write_all(both, replays, tmp_path / "b", True)
    for fa, fb in zip(a, b):
        assert fa.is_file() and fa.stat().st_size > 0
        data = fa.read_bytes()
        if fa.suffix == ".png":
            assert data.startswith(b"\x89PNG\r\n\x1a\n")
        else:
            assert b"<svg" in data[:2000] and data.rstrip().endswith(b"</svg>")
            assert b"<dc:date>" not in data  # no timestamp
        assert data == fb.read_bytes(), f"{fa.name} differs between two writes"
    # no temporaries left behind
    assert sorted(x.name for x in (tmp_path / "a").iterdir()) == sorted(f.name for f in a)


def test_synthetic_mark_changes_figure(small_replays, tmp_path: Path) -> None:
    replays, p = small_replays
    confusion_figure(p, tmp_path / "real", False)
    confusion_figure(p, tmp_path / "synth", True)
    assert (tmp_path / "real.png").read_bytes() != (tmp_path / "synth.png").read_bytes()
    # svg.fonttype=path: the text is drawn as paths, so compare sizes rather than grep the words
    assert (tmp_path / "synth.svg").stat().st_size > (tmp_path / "real.svg").stat().st_size
    assert SYNTHETIC_MARK  # the mark exists and is non-empty

