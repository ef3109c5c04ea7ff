"""Tests of carefulness.io.tables: byte-stable writers and readers that name the file and the problem."""

from __future__ import annotations

from pathlib import Path

import polars as pl
import pytest

from carefulness.errors import TableError
from carefulness.io.tables import (
    concat_parquet,
    empty_frame,
    polars_schema,
    read_csv,
    read_parquet,
    require_columns,
    write_csv,
    write_parquet,
)
from carefulness.schema import PREDICTIONS, TRIALS, names


def test_write_csv_fixed_precision(tmp_path: Path) -> None:
    out = tmp_path / "x.csv"
    write_csv(pl.DataFrame({"a": [1 / 3], "b": ["z"]}), out)
    assert out.read_text() == "a,b\n0.333333,z\n"


def test_parquet_is_byte_stable_and_round_trips(tmp_path: Path) -> None:
    df = pl.DataFrame({"x": [0.1, 0.2, float("nan")], "k": ["a", "b", "c"]})
    write_parquet(df, tmp_path / "a.parquet")
    write_parquet(df, tmp_path / "b.parquet")
    assert (tmp_path / "a.parquet").read_bytes() == (tmp_path / "b.parquet").read_bytes()
    assert read_parquet(tmp_path / "a.parquet", ["x", "k"]).equals(df, null_equal=True)


def test_polars_schema_of_every_table() -> None:
    schema = polars_schema(TRIALS)
    assert list(schema) == names(TRIALS)
    assert schema["step"] == pl.Int32 and schema["synthetic"] == pl.Boolean and schema["x"] == pl.Float64
    assert empty_frame(PREDICTIONS).columns == names(PREDICTIONS)


@pytest.mark.parametrize(
    ("content", "reason"),
    [
        (None, "no such file"),
        (b"", "empty file (0 bytes), not a Parquet table"),
        (b"participant,trial\np01,1\n", "not a Parquet table (it starts with b'part')"),
        (b"PAR1 and then garbage", "unreadable Parquet table ("),
    ],
)
def test_read_parquet_names_the_file_and_the_reason(tmp_path: Path, content: bytes | None, reason: str) -> None:
    path = tmp_path / "steps.parquet"
    if content is not None:
        path.write_bytes(content)
    with pytest.raises(TableError) as info:
        read_parquet(path)
    assert str(info.value).startswith(f"{path}: {reason}")


def test_missing_columns_are_named(tmp_path: Path) -> None:
    path = tmp_path / "other.parquet"
    write_parquet(pl.DataFrame({"participant": ["p01"], "x": [0.1]}), path)
    with pytest.raises(TableError, match=r"other\.parquet: lacks the column\(s\) object, condition, trial"):
        read_parquet(path, ["participant", "object", "condition", "trial"])
    with pytest.raises(TableError, match="lacks the column"):
        require_columns(pl.DataFrame({"a": [1]}), path, ["b"])


def test_read_csv_checks_columns(tmp_path: Path) -> None:
    path = tmp_path / "t.csv"
    path.write_text("a,b\n1,2\n")
    assert read_csv(path, ["a"]).height == 1
    with pytest.raises(TableError, match=r"t\.csv: lacks the column\(s\) c"):
        read_csv(path, ["c"])
    with pytest.raises(TableError, match="no such file"):
        read_csv(tmp_path / "none.csv")


def test_concat_skips_empty_tables_in_path_order(tmp_path: Path) -> None:
    write_parquet(pl.DataFrame({"x": [2.0]}), tmp_path / "b.parquet")
    write_parquet(pl.DataFrame({"x": [1.0]}), tmp_path / "a.parquet")
    write_parquet(pl.DataFrame(), tmp_path / "c.parquet")
    out = concat_parquet([tmp_path / "b.parquet", tmp_path / "c.parquet", tmp_path / "a.parquet"])
    assert out["x"].to_list() == [1.0, 2.0]
    assert concat_parquet([tmp_path / "c.parquet"]).height == 0
    with pytest.raises(TableError, match=r"a\.parquet: lacks the column\(s\) y"):
        concat_parquet([tmp_path / "a.parquet"], required=["y"])
