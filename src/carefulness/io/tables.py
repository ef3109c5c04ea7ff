"""The tables the stages hand each other: Parquet, CSV and text, written atomically and read with checks.

Writers are byte-stable (Parquet without statistics, CSV floats at a fixed
precision) so the same inputs give the same bytes. Readers check that the file
exists, is the right kind and has the columns the caller needs, and raise
:class:`carefulness.errors.TableError` naming the file and what is wrong
(never a library traceback).
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING

from carefulness.errors import TableError
from carefulness.io import atomic
from carefulness.schema import Columns

if TYPE_CHECKING:  # polars is imported lazily: the CLI starts without it
    import polars as pl

__all__ = [
    "concat_parquet",
    "empty_frame",
    "polars_schema",
    "read_csv",
    "read_parquet",
    "require_columns",
    "write_csv",
    "write_parquet",
    "write_text",
]

_PARQUET_MAGIC = b"PAR1"


def polars_schema(columns: Columns) -> dict[str, pl.DataType]:
    """A :mod:`carefulness.schema` column spec as a polars schema."""
    import polars as pl

    types = {"str": pl.String(), "bool": pl.Boolean(), "i32": pl.Int32(), "i64": pl.Int64(), "f64": pl.Float64()}
    return {name: types[kind] for name, kind in columns}


def empty_frame(columns: Columns) -> pl.DataFrame:
    """An empty frame with the spec's columns and types."""
    import polars as pl

    return pl.DataFrame(schema=polars_schema(columns))


def write_parquet(frame: pl.DataFrame, path: str | Path) -> None:
    """Write a polars frame as Parquet atomically, without statistics (byte-stable)."""
    with atomic.atomic_path(path) as tmp:
        frame.write_parquet(tmp, statistics=False)


def write_csv(frame: pl.DataFrame, path: str | Path, float_precision: int = 6) -> None:
    """Write a polars frame as CSV atomically, floats with a fixed precision."""
    with atomic.atomic_path(path) as tmp:
        frame.write_csv(tmp, float_precision=float_precision)


def write_text(path: str | Path, text: str) -> None:
    """Write UTF-8 text atomically."""
    atomic.write_text(path, text)


def require_columns(frame: pl.DataFrame, path: str | Path, required: Iterable[str] | None) -> None:
    """Raise :class:`TableError` naming ``path`` when ``frame`` lacks any of the ``required`` columns."""
    if required is None:
        return
    missing = [c for c in required if c not in frame.columns]
    if missing:
        raise TableError(
            f"lacks the column(s) {', '.join(missing)}; it is not the table this step reads "
            "(was it written by another version or another stage?)",
            path=path,
        )


def read_parquet(path: str | Path, required: Iterable[str] | None = None) -> pl.DataFrame:
    """Read a Parquet table, checking it exists, is Parquet and has the ``required`` columns.

    Raises:
        TableError: missing, empty, not Parquet, unreadable, or without a required column.
    """
    import polars as pl

    path = Path(path)
    if not path.is_file():
        raise TableError("no such file" if not path.exists() else "not a file", path=path)
    with path.open("rb") as fh:
        head = fh.read(4)
    if not head:
        raise TableError("empty file (0 bytes), not a Parquet table", path=path)
    if head != _PARQUET_MAGIC:
        raise TableError(f"not a Parquet table (it starts with {head!r})", path=path)
    try:
        frame = pl.read_parquet(path)
    except Exception as exc:  # noqa: BLE001 - polars raises several kinds; all mean "cannot read"
        raise TableError(f"unreadable Parquet table ({str(exc).splitlines()[0] if str(exc) else type(exc).__name__})",
                         path=path) from None
    require_columns(frame, path, required)
    return frame


def read_csv(
    path: str | Path,
    required: Iterable[str] | None = None,
    *,
    separator: str = ",",
    schema_overrides: dict[str, pl.DataType] | None = None,
    infer_schema: bool = True,
) -> pl.DataFrame:
    """Read a CSV (or TSV) table with the same checks as :func:`read_parquet`."""
    import polars as pl

    path = Path(path)
    if not path.is_file():
        raise TableError("no such file" if not path.exists() else "not a file", path=path)
    try:
        frame = pl.read_csv(path, separator=separator, schema_overrides=schema_overrides, infer_schema=infer_schema)
    except Exception as exc:  # noqa: BLE001
        raise TableError(f"unreadable table ({str(exc).splitlines()[0] if str(exc) else type(exc).__name__})",
                         path=path) from None
    require_columns(frame, path, required)
    return frame


def concat_parquet(
    paths: Sequence[str | Path], empty: pl.DataFrame | None = None, required: Iterable[str] | None = None
) -> pl.DataFrame:
    """The non-empty Parquet tables among ``paths``, in sorted path order, as one frame.

    ``empty`` is returned when there are none (default: an empty frame).
    """
    import polars as pl

    required = None if required is None else list(required)
    frames = [read_parquet(p, None) for p in sorted(Path(p) for p in paths)]
    checked = []
    for p, f in zip(sorted(Path(p) for p in paths), frames):
        if f.height:
            require_columns(f, p, required)
            checked.append(f)
    if not checked:
        return pl.DataFrame() if empty is None else empty
    return pl.concat(checked, how="vertical")
