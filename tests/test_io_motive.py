"""Motive CSV reader: the real 1.21 fixture, both header styles, units, bodies, and bad input."""

from __future__ import annotations

import hashlib
from pathlib import Path

import numpy as np
import pytest

from carefulness.bench.ingest import motive_csv
from carefulness.io import LogFormatError, read_trial, sniff_format
from carefulness.trial import TrialId

FIXTURE = Path(__file__).resolve().parent / "fixtures" / "motive" / "take_format_1.21_meters.csv"
ID = TrialId("p01", "red-cup", "full", "1_right")


def read(path: Path, body: str = "wrist", **kw) -> object:
    return read_trial(path, body=body, identity=ID, **kw)


def write(tmp_path: Path, data: bytes | str, name: str = "take.csv") -> Path:
    p = tmp_path / name
    p.write_bytes(data.encode("utf-8") if isinstance(data, str) else data)
    return p


def small(tmp_path: Path, n: int = 120, **kw) -> Path:
    return write(tmp_path, motive_csv(n, rigid_bodies=("wrist", "cup"), markers_per_body=1, loose_markers=2, **kw))


def lines_of(path: Path) -> list[str]:
    return path.read_bytes().decode("utf-8").split("\r\n")


def rewrite(tmp_path: Path, lines: list[str]) -> Path:
    return write(tmp_path, "\r\n".join(lines), "edited.csv")


def expect_error(path: Path, line: int | None, *words: str, **kw) -> LogFormatError:
    with pytest.raises(LogFormatError) as info:
        read(path, **kw)
    err = info.value
    assert err.path == str(path)
    assert err.line == line
    assert str(err).startswith(f"{path}:{line}: " if line else f"{path}: ")
    for w in words:
        assert w in err.reason, err.reason
    return err


# --- the real export ---------------------------------------------------------------


def test_fixture_values() -> None:
    tr = read(FIXTURE, "Rigid Body 1")
    assert sniff_format(FIXTURE) == "motive-csv"
    assert tr.n_samples == 250 and tr.rate_hz == 120.0 and tr.body == "Rigid Body 1"
    assert tr.t[0] == 0.0 and tr.frame[0] == 0 and tr.frame[-1] == 249
    np.testing.assert_allclose(tr.position[0], [0.060002, 0.019150, 0.076611], atol=1e-9)
    np.testing.assert_allclose(tr.orientation[0], [0.000035, 0.000016, -0.000030, -1.000000], atol=1e-9)
    np.testing.assert_allclose(tr.t[-1], 2.075, atol=1e-9)
    assert tr.valid.all() and tr.length_unit == "m" and tr.source_format == "motive-csv"
    assert tr.source_sha256 == hashlib.sha256(FIXTURE.read_bytes()).hexdigest()
    assert tr.source_path == str(FIXTURE)


def test_fixture_meta() -> None:
    meta = read(FIXTURE, "Rigid Body 1").meta
    assert meta["take_name"] == "Take 2016-01-05 03.49.50 PM"
    assert meta["capture_frame_rate"] == "120.000000"
    assert meta["format_version"] == "1.21"
    assert meta["capture_start_time"] == "2016-01-05 03.49.50.755 PM"
    assert meta["body_type"] == "Rigid Body"


def test_fixture_marker_fallback() -> None:
    tr = read(FIXTURE, "Rigid Body 1:Marker1")
    assert tr.orientation is None and tr.meta["body_type"] == "Marker"
    np.testing.assert_allclose(tr.position[0], [0.009933, 0.019160, 0.009812], atol=1e-9)


def test_fixture_missing_body_lists_bodies() -> None:
    err = expect_error(FIXTURE, 4, "no rigid body or marker named 'wrist'", "rigid bodies: 'Rigid Body 1'",
                       "'Unlabeled:105'")
    assert "Rigid Body 1:Marker3" in err.reason


def test_fixture_untracked_marker_too_few_samples() -> None:
    expect_error(FIXTURE, None, "too few tracked samples of 'Unlabeled:105'", "0 of 250", "min_samples = 24",
                 body="Unlabeled:105")


def test_trial_fields_passed_through() -> None:
    tr = read_trial(FIXTURE, body="Rigid Body 1", identity=ID, task="handover", synthetic=True, label="careful")
    assert tr.id == ID and tr.task == "handover" and tr.synthetic and tr.label == "careful"
    assert read_trial(FIXTURE, body="Rigid Body 1", identity=ID).label is None


# --- synthetic exports ---------------------------------------------------------------


def test_header_styles_agree(tmp_path: Path) -> None:
    new = read(small(tmp_path, labelled=True))
    (tmp_path / "old").mkdir()
    old = read(small(tmp_path / "old", labelled=False))
    assert new.meta["format_version"] == "1.23" and old.meta["format_version"] == "1.21"
    np.testing.assert_array_equal(new.position, old.position)
    np.testing.assert_array_equal(new.orientation, old.orientation)
    np.testing.assert_array_equal(new.t, old.t)


def test_millimetres_converted(tmp_path: Path) -> None:
    m = read(small(tmp_path, unit="Meters"))
    (tmp_path / "mm").mkdir()
    mm = read(small(tmp_path / "mm", unit="Millimeters"))
    assert mm.length_unit == "mm" and m.length_unit == "m"
    np.testing.assert_allclose(mm.position, m.position, atol=6e-7)  # 6 decimals printed in m vs mm
    np.testing.assert_allclose(mm.orientation, m.orientation, atol=0)
    norms = np.linalg.norm(mm.orientation, axis=1)
    np.testing.assert_allclose(norms, 1.0, atol=1e-5)


def test_several_bodies_selected_by_name(tmp_path: Path) -> None:
    p = small(tmp_path)
    wrist, cup = read(p, "wrist"), read(p, "cup")
    assert not np.allclose(wrist.position, cup.position)
    assert read(p, "cup_1").meta["body_type"] == "Rigid Body Marker"


def test_untracked_frames_are_nan(tmp_path: Path) -> None:
    tr = read(small(tmp_path, untracked_every=10))
    assert (~tr.valid).sum() == 12 and np.isnan(tr.position[::10]).all()
    assert np.isnan(tr.orientation[::10]).all() and np.isfinite(tr.orientation[1]).all()


def test_non_ascii_header(tmp_path: Path) -> None:
    data = motive_csv(60, rigid_bodies=("Handgelenk_rechts_ä", "Tasse"), take_name="Versuch Müller °1")
    tr = read(write(tmp_path, data), "Handgelenk_rechts_ä")
    assert tr.meta["take_name"] == "Versuch Müller °1" and tr.body == "Handgelenk_rechts_ä"
    cp = write(tmp_path, data.decode("utf-8").encode("cp1252"), "cp1252.csv")
    tr2 = read(cp, "Handgelenk_rechts_ä")
    assert tr2.meta["header_encoding"] == "cp1252"
    np.testing.assert_array_equal(tr.position, tr2.position)


def test_bom_and_lf_endings(tmp_path: Path) -> None:
    data = motive_csv(60).replace(b"\r\n", b"\n")
    tr = read(write(tmp_path, b"\xef\xbb\xbf" + data))
    assert tr.n_samples == 60 and tr.valid.all()


# --- bad input ---------------------------------------------------------------------------


def test_empty_file(tmp_path: Path) -> None:
    expect_error(write(tmp_path, b""), None, "file is empty")


def test_header_only(tmp_path: Path) -> None:
    lines = lines_of(small(tmp_path))[:7]
    expect_error(rewrite(tmp_path, lines), 8, "no data rows after the header")


def test_truncated_last_line(tmp_path: Path) -> None:
    p = small(tmp_path)
    data = p.read_bytes().rstrip(b"\r\n")
    cut = write(tmp_path, data[: data.rindex(b",") - 3], "cut.csv")
    expect_error(cut, 7 + 120, "last line is truncated", "the file was cut short")


def test_wrong_field_count_mid_file(tmp_path: Path) -> None:
    lines = lines_of(small(tmp_path))
    lines[20] += ",0.1"
    expect_error(rewrite(tmp_path, lines), 21, "fields where the header and the other rows have")


def test_non_numeric_field(tmp_path: Path) -> None:
    lines = lines_of(small(tmp_path))
    f = lines[30].split(",")
    f[7] = "abc"  # wrist position Y
    lines[30] = ",".join(f)
    expect_error(rewrite(tmp_path, lines), 31, "non-numeric field 'abc' in column 8", "Rigid Body wrist Position Y")


@pytest.mark.parametrize("literal", ["nan", "NaN", "inf", "-Infinity"])
def test_literal_nan_inf(tmp_path: Path, literal: str) -> None:
    lines = lines_of(small(tmp_path))
    f = lines[40].split(",")
    f[6] = literal
    lines[40] = ",".join(f)
    expect_error(rewrite(tmp_path, lines), 41, f"literal '{literal}' in column 7", "must be empty fields")


def test_value_out_of_range(tmp_path: Path) -> None:
    lines = lines_of(small(tmp_path))
    f = lines[40].split(",")
    f[6] = "1e999"
    lines[40] = ",".join(f)
    expect_error(rewrite(tmp_path, lines), 41, "out of the floating-point range")


def test_malformed_motive_header(tmp_path: Path) -> None:
    p = write(tmp_path, "Format Version,1.23,Take Name,x\r\n\r\n0,0.0,1,2,3\r\n1,0.1,1,2,3\r\n")
    expect_error(p, 4, "not a complete Motive header", "no 'Frame,Time' row")


def test_missing_type_rows(tmp_path: Path) -> None:
    lines = lines_of(small(tmp_path))
    del lines[2:4]  # drop Type and Name rows
    expect_error(rewrite(tmp_path, lines), 5, "not a Motive header", "Type, Name, ID")


def test_header_row_length_mismatch(tmp_path: Path) -> None:
    lines = lines_of(small(tmp_path))
    lines[3] = lines[3].rsplit(",", 2)[0]
    expect_error(rewrite(tmp_path, lines), 4, "the name row has", "fields where the 'Frame,Time' row has")


def test_unknown_length_unit(tmp_path: Path) -> None:
    lines = lines_of(small(tmp_path))
    lines[0] = lines[0].replace("Length Units,Meters", "Length Units,Furlongs")
    expect_error(rewrite(tmp_path, lines), 1, "unknown length unit 'Furlongs'", "Meters")


def test_bad_frame_rate(tmp_path: Path) -> None:
    lines = lines_of(small(tmp_path))
    lines[0] = lines[0].replace("Export Frame Rate,120.000000", "Export Frame Rate,fast")
    expect_error(rewrite(tmp_path, lines), 1, "Export Frame Rate 'fast' is not a positive number")


def test_duplicated_time(tmp_path: Path) -> None:
    lines = lines_of(small(tmp_path))
    f, g = lines[50].split(","), lines[51].split(",")
    g[1] = f[1]
    lines[51] = ",".join(g)
    expect_error(rewrite(tmp_path, lines), 52, "duplicated time stamp", "same as on line 51")


def test_time_backwards(tmp_path: Path) -> None:
    lines = lines_of(small(tmp_path))
    lines[60], lines[61] = lines[61], lines[60]
    expect_error(rewrite(tmp_path, lines), 62, "time goes backwards", "on line 61", "must increase")


def test_gap_too_long(tmp_path: Path) -> None:
    lines = lines_of(small(tmp_path, n=200))
    for i in range(50, 90):  # 40 frames = 0.333 s of untracked wrist
        f = lines[i].split(",")
        f[2:9] = [""] * 7
        lines[i] = ",".join(f)
    err = expect_error(rewrite(tmp_path, lines), 51, "gap of 0.333 s", "'wrist'", "lines 51-90", "max_gap_s = 0.25")
    assert read(err.path, max_gap_s=0.5).n_samples == 200


def test_too_few_samples(tmp_path: Path) -> None:
    expect_error(small(tmp_path, n=10), None, "too few tracked samples of 'wrist': 10 of 10", "min_samples = 24")


def test_file_too_large_checked_before_reading(tmp_path: Path) -> None:
    p = tmp_path / "huge.csv"
    with open(p, "wb") as fh:
        fh.write(b"Format Version,1.23\r\n")
        fh.truncate(3_000_000)  # sparse: no memory or disk needed
    expect_error(p, None, "file is 3.0 MB, larger than max_file_mb = 2 MB", max_file_mb=2)


def test_unrecognised_text_header(tmp_path: Path) -> None:
    p = write(tmp_path, "time,x,y,z\n0,1,2,3\n")
    expect_error(p, 1, "unrecognised header 'time,x,y,z'", "Motive", "legacy", "C3D")


def test_missing_file(tmp_path: Path) -> None:
    expect_error(tmp_path / "nope.csv", None, "cannot open the file")
