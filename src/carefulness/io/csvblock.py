"""Strict, fast parsing of the numeric rows of a CSV log (everything after the header).

The fast path counts the fields of every line with whole-buffer numpy
operations and hands only the wanted columns to ``polars.read_csv``. Any problem is located afterwards, on the offending line
only, to name the line and the field in a :class:`LogFormatError`.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from carefulness.errors import LogFormatError

_NUMBER = re.compile(rb"[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?")
_NAN_INF = re.compile(rb"[+-]?(?:nan|inf|infinity|1\.#inf|1\.#ind|1\.#qnan)", re.IGNORECASE)


def show(raw: bytes, limit: int = 40) -> str:
    """Printable form of a field for a message (decoded leniently, shortened)."""
    text = raw.decode("utf-8", "replace")
    return repr(text if len(text) <= limit else text[:limit] + "...")


def field_problem(field: bytes, column: int, name: str) -> str | None:
    """Why one field is not a number or empty (None when it is fine). ``column`` is 1-based."""
    s = field.strip(b" \t\r")
    if not s or _NUMBER.fullmatch(s):
        return None
    what = f"column {column}" + (f" ({name})" if name else "")
    if _NAN_INF.fullmatch(s):
        return f"literal {show(s)} in {what}; untracked values must be empty fields, not NaN or infinity"
    return f"non-numeric field {show(s)} in {what}"


def _line_problem(line: bytes, n_fields: int, names: Sequence[str], is_last: bool) -> str | None:
    """Why one data line is bad, or None."""
    body = line.rstrip(b"\r")
    if not body.strip():
        return "blank line inside the data rows"
    if b"\r" in body:
        return "stray carriage return inside the line"
    fields = body.split(b",")
    if len(fields) != n_fields:
        if is_last and len(fields) < n_fields:
            return (
                f"last line is truncated: {len(fields)} of {n_fields} fields "
                "(the file was cut short; export or copy it again)"
            )
        return f"{len(fields)} fields where the header and the other rows have {n_fields}"
    for j, f in enumerate(fields):
        why = field_problem(f, j + 1, names[j] if j < len(names) else "")
        if why:
            return why
    return None


_TOP_BITS = np.array([0x00, 0x80, 0xC0, 0xE0, 0xF0, 0xF8, 0xFC, 0xFE], dtype=np.uint8)


def fields_per_line(arr: np.ndarray, starts: np.ndarray, sep: int = 44) -> np.ndarray:
    """Number of ``sep``-separated fields of each line; ``starts`` are the lines' first byte offsets.

    Counts separators on a bit-packed copy of the buffer (8 bytes per word),
    which is several times faster than reducing the byte array itself.
    """
    packed = np.packbits(arr == sep)
    ones = np.bitwise_count(packed)
    idx = starts >> 3
    seg = np.add.reduceat(ones, idx, dtype=np.int64) if idx.size else np.zeros(0, np.int64)
    seg[:-1][idx[:-1] == idx[1:]] = 0
    bounds = np.concatenate((starts, [arr.size]))
    bi = np.minimum(bounds >> 3, max(packed.size - 1, 0))
    partial = np.bitwise_count(packed[bi] & _TOP_BITS[bounds & 7]).astype(np.int64) if packed.size else \
        np.zeros(bounds.size, np.int64)
    partial[-1] = 0  # the last segment of reduceat runs to the end of the buffer
    return seg - partial[:-1] + partial[1:] + 1


def parse_block(data: bytes, path: str | Path, *, first_line: int, n_fields: int, columns: Sequence[int],
                names: Sequence[str] = (), offset: int = 0, skip_lines: int = 0) -> np.ndarray:
    """Parse the numeric rows of a CSV log.

    Every line must have ``n_fields`` comma-separated fields; the fields of
    ``columns`` must be numbers or empty. Fields of other columns are not
    parsed (other bodies' data do not concern this trial). Trailing blank
    lines are ignored.

    Args:
        data: the file's bytes; the rows start at byte ``offset``, after
            ``skip_lines`` header lines (both 0 for a file with no header).
        path: the file, for messages.
        first_line: 1-based line number of the first row in the file.
        n_fields: fields every row must have.
        columns: 0-based indices of the columns to return.
        names: optional column names (all ``n_fields``), for messages.

    Returns:
        float64 array (n_rows, len(columns)); empty fields are NaN.

    Raises:
        LogFormatError: a row with the wrong number of fields (e.g. a truncated
            last line), a blank line, a non-numeric field, a literal NaN or
            infinity, or a value out of the float range.
    """
    end = len(data)
    while end > offset and data[end - 1] in (10, 13):
        end -= 1
    if end <= offset or (end - offset < 4096 and not data[offset:end].strip()):
        raise LogFormatError(path, "no data rows after the header", line=first_line)
    arr = np.frombuffer(data, dtype=np.uint8, count=end - offset, offset=offset)
    nl = np.flatnonzero(arr == 10)
    starts = np.concatenate(([0], nl + 1))
    ends = np.concatenate((nl, [arr.size]))
    counts = fields_per_line(arr, starts)
    bad = np.flatnonzero((counts != n_fields) | (ends - starts <= 1))
    block = _Lines(data, offset, starts, ends)
    for k in bad.tolist():
        why = _line_problem(block.line(k), n_fields, names, is_last=k == len(starts) - 1)
        if why:
            raise LogFormatError(path, why, line=first_line + k)
    values, odd = _polars_columns(data, skip_lines, path, n_fields, columns, block, first_line, names)
    if odd is not None:
        why = _line_problem(block.line(odd), n_fields, names, is_last=odd == len(starts) - 1)
        raise LogFormatError(path, why or "value out of the floating-point range", line=first_line + odd)
    return values


class _Lines:
    """Lazy access to the data lines of a file (for diagnosis only)."""

    def __init__(self, data: bytes, offset: int, starts: np.ndarray, ends: np.ndarray) -> None:
        self.data, self.offset, self.starts, self.ends = data, offset, starts, ends

    def __len__(self) -> int:
        return len(self.starts)

    def line(self, k: int) -> bytes:
        return self.data[self.offset + int(self.starts[k]):self.offset + int(self.ends[k])]


def _polars_columns(data: bytes, skip_lines: int, path: str | Path, n_fields: int, columns: Sequence[int],
                    block: _Lines, first_line: int, names: Sequence[str]) -> tuple[np.ndarray, int | None]:
    """Read ``columns`` of the checked rows with polars; locate any parse failure.

    Returns the values and the index of the first row holding a NaN or an
    infinity (written as such, or out of range), or None.
    """
    import polars as pl

    wanted = sorted(set(int(c) for c in columns))
    schema = {f"c{i}": pl.Float64 for i in range(n_fields)}
    try:
        df = pl.read_csv(data, has_header=False, columns=wanted, schema=schema, quote_char=None,
                         skip_lines=skip_lines, n_rows=len(block), raise_if_empty=True,
                         truncate_ragged_lines=False, infer_schema=False)
    except Exception as exc:  # noqa: BLE001 - polars raises several types; all are bad content
        for k in range(len(block)):
            line = block.line(k).rstrip(b"\r").split(b",")
            for j in wanted:
                why = field_problem(line[j], j + 1, names[j] if j < len(names) else "")
                if why:
                    raise LogFormatError(path, why, line=first_line + k) from None
        first = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise LogFormatError(path, f"the data rows could not be parsed as numbers ({first})") from None
    if df.height != len(block):
        raise LogFormatError(path, f"read {df.height} data rows where the file has {len(block)} lines")
    odd = df.select(
        pl.any_horizontal([(pl.col(c).is_nan() | pl.col(c).is_infinite()).fill_null(False) for c in df.columns])
    ).to_series().arg_true()
    values = np.column_stack([df.get_column(f"c{c}").to_numpy().astype(np.float64, copy=False) for c in columns])
    return values, int(odd[0]) if len(odd) else None
