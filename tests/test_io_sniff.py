"""Format sniffing by content, not by extension."""

from __future__ import annotations

from pathlib import Path

import pytest

from carefulness.io import LogFormatError, sniff_format
from carefulness.io.sniff import sniff_bytes


@pytest.mark.parametrize(
    ("head", "fmt"),
    [
        (b"Format Version,1.23,Take Name,x\r\n", "motive-csv"),
        (b"\xef\xbb\xbfFormat Version,1.21\r\n", "motive-csv"),
        (b"0.000000,0.1,0.2,0.3\n", "legacy-csv"),
        (b"12,,,\n", "legacy-csv"),
        (b"0.0;0.1;0.2;0.3\n", "legacy-csv"),
        (b"\x02\x50\x02\x00" + bytes(508), "c3d"),
    ],
)
def test_formats(head: bytes, fmt: str) -> None:
    assert sniff_bytes(head) == fmt


def test_extension_does_not_decide(tmp_path: Path) -> None:
    p = tmp_path / "take.c3d"
    p.write_bytes(b"Format Version,1.23\r\n")
    assert sniff_format(p) == "motive-csv"
    q = tmp_path / "trial.csv"
    q.write_bytes(b"\x02\x50" + bytes(600))
    assert sniff_format(q) == "c3d"


@pytest.mark.parametrize(
    ("head", "line", "words"),
    [
        (b"", None, "file is empty"),
        (b"x,y,z\n1,2,3\n", 1, "unrecognised header 'x,y,z': neither a Motive CSV export"),
        (b"\x00\x01\x02\x03garbage", None, "binary file that is not a C3D"),
        (b"\n0,1,2,3\n", 1, "line 1 is blank"),
        (b"XPos,YPos\n", 1, "unrecognised header 'XPos,YPos'"),
    ],
)
def test_unknown(tmp_path: Path, head: bytes, line: int | None, words: str) -> None:
    p = tmp_path / "f.csv"
    p.write_bytes(head)
    with pytest.raises(LogFormatError) as info:
        sniff_format(p)
    assert info.value.line == line and words in info.value.reason and str(info.value).startswith(str(p))
