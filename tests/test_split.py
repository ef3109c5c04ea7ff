"""The train / test / pick-place split: the scalar and the polars versions agree."""

from __future__ import annotations

import polars as pl
from hypothesis import given, settings
from hypothesis import strategies as st

from carefulness.split import PICK_PLACE, SPLITS, TEST, TRAIN, UNLABELLED, split_expr, split_of

NAMES = st.sampled_from(["p01", "p02", "p03", "p10", "red-cup", "champagne", "", "P01", "p01 "])
TASKS = st.sampled_from(["handover", "pick-place", "Pick-Place", ""])
LABELS_ = st.sampled_from(["careful", "not_careful", None])


def cfg_of(participants: list[str], objects: list[str]) -> dict:
    return {"split": {"train": {"participants": participants, "objects": objects}}}


PAPER = cfg_of(["p01", "p02", "p03"], ["red-cup"])


def test_paper_split() -> None:
    assert split_of("p01", "red-cup", "handover", "careful", PAPER) == TRAIN
    assert split_of("p01", "champagne", "handover", "careful", PAPER) == TEST  # new cup
    assert split_of("p04", "red-cup", "handover", "not_careful", PAPER) == TEST  # new participant
    assert split_of("p01", "red-cup", "pick-place", "careful", PAPER) == PICK_PLACE
    # an unlabelled condition (half) is never trained on or scored, whoever and whatever it is
    assert split_of("p01", "red-cup", "handover", None, PAPER) == UNLABELLED
    assert split_of("p07", "blue-mug", "pick-place", None, PAPER) == UNLABELLED


def test_names_are_exact_not_substrings() -> None:
    cfg = cfg_of(["p1"], ["cup"])
    assert split_of("p10", "cup", "handover", "careful", cfg) == TEST
    assert split_of("p1", "red-cup", "handover", "careful", cfg) == TEST


@settings(max_examples=150, deadline=None)
@given(
    rows=st.lists(st.tuples(NAMES, NAMES, TASKS, LABELS_), min_size=1, max_size=12),
    participants=st.lists(NAMES, min_size=1, max_size=4, unique=True),
    objects=st.lists(NAMES, min_size=1, max_size=3, unique=True),
)
def test_split_expr_agrees_with_split_of(rows, participants, objects) -> None:
    cfg = cfg_of(participants, objects)
    df = pl.DataFrame(rows, schema={"participant": pl.String, "object": pl.String, "task": pl.String,
                                    "label": pl.String}, orient="row")
    got = df.with_columns(split_expr(cfg))["split"].to_list()
    want = [split_of(p, o, t, lab, cfg) for p, o, t, lab in rows]
    assert got == want
    for (p, o, t, lab), s in zip(rows, got):
        if lab is None:
            assert s == UNLABELLED
        elif t == "pick-place":
            assert s == PICK_PLACE  # never trained on, whatever the config says
        assert s in SPLITS
        assert (s == TRAIN) == (lab is not None and t != "pick-place" and p in participants and o in objects)


@settings(max_examples=50, deadline=None)
@given(participants=st.lists(NAMES, min_size=1, max_size=4), objects=st.lists(NAMES, min_size=1, max_size=3))
def test_pick_place_never_train(participants, objects) -> None:
    cfg = cfg_of(participants, objects)
    for p in participants:
        for o in objects:
            assert split_of(p, o, "pick-place", "careful", cfg) == PICK_PLACE
            assert split_of(p, o, "handover", "careful", cfg) == TRAIN
    df = pl.DataFrame({"participant": participants[:1] * 2, "object": objects[:1] * 2, "task": ["pick-place"] * 2,
                       "label": ["careful", "not_careful"]})
    assert df.with_columns(split_expr(cfg))["split"].to_list() == [PICK_PLACE] * 2


def test_split_expr_is_named_split() -> None:
    df = pl.DataFrame({"participant": ["p01"], "object": ["red-cup"], "task": ["handover"], "label": ["careful"]})
    assert df.with_columns(split_expr(PAPER)).columns == ["participant", "object", "task", "label", "split"]


def test_split_expr_null_task_is_not_pick_place() -> None:
    # A null task is not pick-place; it falls through to train/test like split_of(None...).
    df = pl.DataFrame(
        {"participant": ["p01", "p09"], "object": ["red-cup", "red-cup"], "task": [None, None],
         "label": ["careful", "careful"]},
        schema={"participant": pl.String, "object": pl.String, "task": pl.String, "label": pl.String},
    )
    got = df.with_columns(split_expr(PAPER))["split"].to_list()
    assert got == [split_of("p01", "red-cup", None, "careful", PAPER), split_of("p09", "red-cup", None, "careful", PAPER)]
