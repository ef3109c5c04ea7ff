"""The train / test / pick-place split: the scalar and the polars versions agree."""

from __future__ import annotations

import polars as pl
from hypothesis import given, settings
from hypothesis import strategies as st

from carefulness.split import (
    LOPO_ALL,
    PAPER_FOLD,
    PICK_PLACE,
    SPLITS,
    TEST,
    TRAIN,
    UNLABELLED,
    Fold,
    folds,
    lopo_fold_of,
    split_expr,
    split_of,
)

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


# ------------------------------------------------------------------------------------------------------- folds


def lopo_cfg(participants=("p01", "p02", "p03"), objects=("red-cup",), lopo=True, tasks=("handover",)) -> dict:
    return {**cfg_of(list(participants), list(objects)),
            "evaluation": {"lopo": lopo, "lopo_train_tasks": list(tasks)}}


TASKS_OF = {"p01": "handover", "p02": "handover", "p03": "handover", "p04": "handover", "p05": "handover",
            "p07": "pick-place", "p08": "pick-place"}


def test_folds_by_hand() -> None:
    f = folds(lopo_cfg(), TASKS_OF)
    assert list(f) == ["paper", "lopo-p01", "lopo-p02", "lopo-p03", "lopo-p04", "lopo-p05", LOPO_ALL]
    assert f["paper"] == Fold("paper", ("p01", "p02", "p03"), ("red-cup",), None)
    assert f["lopo-p02"] == Fold("lopo-p02", ("p01", "p03", "p04", "p05"), None, "p02")
    # pick-and-place participants are outside the pool: lopo-all, trained on the whole pool, predicts them
    assert f[LOPO_ALL] == Fold(LOPO_ALL, ("p01", "p02", "p03", "p04", "p05"), None, None)
    assert PAPER_FOLD == "paper"


def test_folds_without_lopo_is_the_paper_split_only() -> None:
    assert list(folds(lopo_cfg(lopo=False), TASKS_OF)) == ["paper"]
    assert list(folds(cfg_of(["p01"], ["red-cup"]), TASKS_OF)) == ["paper"]  # no evaluation section


def test_lopo_all_only_when_someone_is_outside_the_pool() -> None:
    handovers = {p: t for p, t in TASKS_OF.items() if t == "handover"}
    assert LOPO_ALL not in folds(lopo_cfg(), handovers)
    # both tasks in the pool: everyone has a lopo-<p> fold, nobody needs lopo-all
    f = folds(lopo_cfg(tasks=("handover", "pick-place")), TASKS_OF)
    assert LOPO_ALL not in f and {f"lopo-{p}" for p in TASKS_OF} <= set(f)


def test_paper_fold_keeps_only_participants_that_exist() -> None:
    f = folds(lopo_cfg(participants=("p01", "p02", "p99")), TASKS_OF)
    assert f["paper"].participants == ("p01", "p02")


PEOPLE = st.dictionaries(st.sampled_from([f"p{i:02d}" for i in range(12)]),
                         st.sampled_from(["handover", "pick-place"]), min_size=1, max_size=10)


@settings(max_examples=150, deadline=None)
@given(tasks=PEOPLE, train=st.lists(st.sampled_from([f"p{i:02d}" for i in range(14)]), min_size=1, max_size=4,
                                    unique=True),
       pool_tasks=st.sampled_from([("handover",), ("pick-place",), ("handover", "pick-place")]))
def test_every_participant_is_predicted_by_a_fold_that_never_saw_them(tasks, train, pool_tasks) -> None:
    f = folds(lopo_cfg(participants=train, tasks=pool_tasks), tasks)
    pool = sorted(p for p, t in tasks.items() if t in pool_tasks)
    assert [n for n in f if n.startswith("lopo-") and n != LOPO_ALL] == [f"lopo-{p}" for p in pool]
    for name, fold in f.items():
        assert fold.name == name
        if fold.held_out is not None:
            assert fold.held_out not in fold.participants
            assert set(fold.participants) == set(pool) - {fold.held_out}
            assert fold.objects is None
    assert (LOPO_ALL in f) == any(p not in pool for p in tasks)
    for p in tasks:
        name = lopo_fold_of(p, f)
        assert name is not None and name in f
        assert p not in f[name].participants
        assert name == (f"lopo-{p}" if p in pool else LOPO_ALL)


def test_lopo_fold_of() -> None:
    names = ["paper", "lopo-p01", "lopo-p02", LOPO_ALL]
    assert lopo_fold_of("p01", names) == "lopo-p01"
    assert lopo_fold_of("p07", names) == LOPO_ALL
    assert lopo_fold_of("p07", ["paper", "lopo-p01"]) is None
    assert lopo_fold_of("p01", ["paper"]) is None
    assert lopo_fold_of("p0", names) == LOPO_ALL  # whole names, not prefixes
    assert lopo_fold_of("p01", {"paper": 1, "lopo-p01": 2}) == "lopo-p01"  # a dict of folds works too


def test_a_participant_named_all_is_still_held_out() -> None:
    """Participant folders are free names: one called 'all' must not share its fold with lopo-all (trained on the
    whole pool, 'all' included) when someone is outside the pool."""
    tasks = {"all": "handover", "p01": "handover", "p02": "handover", "p07": "pick-place"}
    f = folds(lopo_cfg(participants=("p01",)), tasks)
    for p in tasks:
        name = lopo_fold_of(p, f)
        assert name is not None and p not in f[name].participants, (p, name, f[name])
