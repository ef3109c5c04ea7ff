"""The ``logs/`` layout: ``<participant>/<object>/<condition>/<trial>.<ext>`` plus ``participants.tsv``.

``participants.tsv`` is tab-separated with a header row; columns
``participant``, ``task`` (``handover`` or ``pick-place``), ``synthetic``
(``yes``/``no``, optional, default ``no``) and ``notes`` (optional). Blank
lines and lines starting with ``#`` are ignored. Every participant folder
needs a row and every row a folder.
"""

from __future__ import annotations

import os
from collections.abc import Collection
from pathlib import Path
from typing import Any

from carefulness.errors import LogFormatError
from carefulness.trial import TrialId

PARTICIPANTS_TSV = "participants.tsv"
#: Extensions of log files (case-insensitive); ``.mcap`` and ``.db3`` are ROS 2 bags' storage files.
DATA_SUFFIXES = (".csv", ".c3d", ".txt", ".mcap", ".db3")
TASKS = ("handover", "pick-place")
REQUIRED_COLUMNS = ("participant", "task")
OPTIONAL_COLUMNS = ("synthetic", "notes")
_YES_NO = {"yes": True, "no": False, "": False}


def _is_data_file(p: Path) -> bool:
    return p.suffix.lower() in DATA_SUFFIXES and not p.name.startswith(".")


def identity_from_path(
    path: str | Path, logs_root: str | Path | None = None, conditions: Collection[str] = ()
) -> TrialId | None:
    """The trial identity of a log file path, or None if it does not follow the layout.

    With ``logs_root`` the path must lie exactly 4 levels below it
    (``<participant>/<object>/<condition>/<trial>.<ext>``); without, the last
    four components are used if the condition level is one of ``conditions``
    (the config's condition folder names), so a deep path elsewhere is not
    mistaken for a trial identity. The trial is the file stem (``1_right``,
    ``trial03``). Hidden components and unknown extensions give None.
    """
    p = Path(path)
    if logs_root is not None:
        try:
            parts = Path(os.path.abspath(p)).relative_to(os.path.abspath(logs_root)).parts
        except ValueError:
            return None
        if len(parts) != 4:
            return None
    else:
        parts = p.parts[-4:]
        # Without a root the last four parts are a guess: take it only when the
        # condition level is a real condition, so a deep path elsewhere is not
        # mistaken for a trial identity.
        if len(p.parts) < 4 or parts[2] not in conditions:
            return None
    participant, obj, condition, name = parts
    stem = Path(name).stem
    if not _is_data_file(Path(name)) or not stem:
        return None
    if any(not s or s.startswith(".") or s in (os.sep, "..") for s in (participant, obj, condition)):
        return None
    return TrialId(participant=participant, object=obj, condition=condition, trial=stem)


def read_participants(tsv_path: str | Path) -> list[dict[str, Any]]:
    """Rows of ``participants.tsv``: ``{"participant", "task", "synthetic" (bool), "notes", "line"}``.

    Raises:
        LogFormatError: missing file, missing column, unknown task or synthetic
            value, empty or duplicated participant, too many fields; naming the
            file and the 1-based line.
    """
    try:
        text = Path(tsv_path).read_bytes().decode("utf-8-sig")
    except OSError as exc:
        raise LogFormatError(tsv_path, f"cannot read participants.tsv ({exc.strerror or exc})") from None
    except UnicodeDecodeError as exc:
        raise LogFormatError(tsv_path, f"participants.tsv is not UTF-8 text ({exc.reason})") from None
    rows = [(i, line.rstrip("\r")) for i, line in enumerate(text.split("\n"), start=1)]
    rows = [(i, line) for i, line in rows if line.strip() and not line.lstrip().startswith("#")]
    if not rows:
        raise LogFormatError(tsv_path, "participants.tsv is empty; it needs a header row: participant<TAB>task<TAB>synthetic<TAB>notes")
    header_line, header = rows[0]
    columns = [c.strip() for c in header.split("\t")]
    missing = [c for c in REQUIRED_COLUMNS if c not in columns]
    unknown = [c for c in columns if c not in REQUIRED_COLUMNS + OPTIONAL_COLUMNS]
    if missing or unknown or len(set(columns)) != len(columns):
        raise LogFormatError(
            tsv_path,
            f"header row must name the tab-separated columns participant, task[, synthetic][, notes]; got {columns!r}",
            line=header_line,
        )
    out: list[dict[str, Any]] = []
    seen: dict[str, int] = {}
    for line_no, line in rows[1:]:
        row = _participant_row(tsv_path, line_no, line, columns)
        if row["participant"] in seen:
            raise LogFormatError(tsv_path, f"participant {row['participant']!r} is listed twice "
                                 f"(also on line {seen[row['participant']]})", line=line_no)
        seen[row["participant"]] = line_no
        out.append(row)
    return out


def _participant_row(tsv_path: str | Path, line_no: int, line: str, columns: list[str]) -> dict[str, Any]:
    values = [v.strip() for v in line.split("\t")]
    if len(values) > len(columns):
        raise LogFormatError(tsv_path, f"{len(values)} tab-separated fields where the header has {len(columns)}",
                             line=line_no)
    rec = dict(zip(columns, values + [""] * (len(columns) - len(values))))
    participant, task = rec["participant"], rec["task"]
    if not participant or "/" in participant or participant.startswith("."):
        raise LogFormatError(tsv_path, f"participant {participant!r} is not a folder name", line=line_no)
    if task not in TASKS:
        raise LogFormatError(tsv_path, f"task {task!r} of {participant!r} is not one of {', '.join(TASKS)}",
                             line=line_no)
    synthetic = rec.get("synthetic", "").lower()
    if synthetic not in _YES_NO:
        raise LogFormatError(tsv_path, f"synthetic {rec['synthetic']!r} of {participant!r} is not yes or no",
                             line=line_no)
    return {"participant": participant, "task": task, "synthetic": _YES_NO[synthetic],
            "notes": rec.get("notes", ""), "line": line_no}


def _visible_dirs(root: Path) -> list[Path]:
    return sorted(p for p in root.iterdir() if p.is_dir() and not p.name.startswith("."))


def discover_trials(logs_root: str | Path, participant: str) -> list[Path]:
    """Log files of one participant at ``<participant>/<object>/<condition>/<trial>.<ext>``, sorted.

    Extensions ``.csv``, ``.c3d``, ``.txt`` (any case); hidden files and
    folders are skipped. Files at another depth are not returned;
    :func:`check_layout` reports them.
    """
    base = Path(logs_root) / participant
    if not base.is_dir():
        return []
    found = [
        f
        for obj in _visible_dirs(base)
        for cond in _visible_dirs(obj)
        for f in cond.iterdir()
        if f.is_file() and _is_data_file(f)
    ]
    return sorted(found, key=lambda p: p.parts)


def _misplaced(base: Path) -> list[Path]:
    """Log files under a participant folder that are not at the layout's depth."""
    out = []
    for dirpath, dirnames, filenames in os.walk(base):
        dirnames[:] = sorted(d for d in dirnames if not d.startswith("."))
        depth = len(Path(dirpath).relative_to(base).parts)
        out += [Path(dirpath) / f for f in sorted(filenames) if depth != 2 and _is_data_file(Path(f))]
    return out


def check_layout(logs_root: str | Path, conditions: Collection[str] | None = None) -> list[LogFormatError]:
    """Problems with a logs folder, as errors (empty list = fine).

    Reports: a missing or malformed participants.tsv; a participant folder
    with no row; a row with no folder; a participant with no log files; log
    files not at ``<participant>/<object>/<condition>/<trial>.<ext>``; with
    ``conditions`` (the config's condition folder names), every condition
    folder not among them.
    """
    root = Path(logs_root)
    tsv = root / PARTICIPANTS_TSV
    if not root.is_dir():
        return [LogFormatError(root, "logs folder does not exist")]
    if not tsv.is_file():
        return [LogFormatError(tsv, "missing participants.tsv (columns participant, task, synthetic, notes)")]
    try:
        rows = read_participants(tsv)
    except LogFormatError as err:
        return [err]
    problems: list[LogFormatError] = []
    listed = {r["participant"]: r for r in rows}
    folders = {p.name for p in _visible_dirs(root)}
    for name in sorted(folders - listed.keys()):
        problems.append(LogFormatError(
            tsv, f"folder {name}/ has no row in participants.tsv (add: {name}<TAB>handover|pick-place<TAB>no<TAB>notes)"))
    for r in rows:
        if r["participant"] not in folders:
            problems.append(LogFormatError(
                tsv, f"participant {r['participant']!r} has no folder {root / r['participant']}", line=r["line"]))
        elif not discover_trials(root, r["participant"]):
            problems.append(LogFormatError(
                tsv, f"participant {r['participant']!r} has no log files at "
                f"{r['participant']}/<object>/<condition>/<trial>.csv|c3d|txt", line=r["line"]))
    for name in sorted(folders & listed.keys()):
        if conditions is not None:
            for obj in _visible_dirs(root / name):
                for cond in _visible_dirs(obj):
                    if cond.name not in conditions:
                        problems.append(LogFormatError(
                            cond, f"unknown condition folder {cond.name!r}; the known ones are "
                            f"{', '.join(sorted(conditions))} (add it to the conditions table of the config, "
                            "with its label or null, or rename the folder)"))
        for f in _misplaced(root / name):
            problems.append(LogFormatError(
                f, "log file not at <participant>/<object>/<condition>/<trial>.<ext>; it is not read"))
    return problems
