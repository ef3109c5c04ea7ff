"""Time of the whole workflow: a clean run, a no-op rerun, and how it grows with the cohort.

``run(scales=(1, 4), cores=2)`` copies the logs into a scratch folder (at
scale k every participant folder appears k times, the copies under new ids
``<participant>x<i>``: the same trials, more participants; the training split
stays the original participants), runs snakemake from an empty results folder,
then again with nothing to do, and reads the per-rule ``benchmark:`` files
(wall and CPU seconds per job, summed per rule). Needs the ``snakemake`` of
this environment; run from the repository.
"""

from __future__ import annotations

import csv
import os
import shutil
import subprocess
import sys
import tempfile
import time
from collections import defaultdict
from pathlib import Path
from typing import Any

from carefulness.errors import CarefulnessError

__all__ = ["per_rule_times", "run", "scaled_cohort"]


def scaled_cohort(src: Path, dst: Path, scale: int) -> int:
    """The logs of ``src`` in ``dst``, every participant ``scale`` times; returns the number of participants."""
    dst.mkdir(parents=True)
    lines = (src / "participants.tsv").read_text(encoding="utf-8").splitlines()
    header, rows = lines[0], [ln for ln in lines[1:] if ln.strip()]
    out = [header]
    for row in rows:
        pid = row.split("\t")[0]
        for i in range(scale):
            new = pid if i == 0 else f"{pid}x{i + 1}"
            shutil.copytree(src / pid, dst / new)
            out.append("\t".join([new, *row.split("\t")[1:]]))
    for extra in src.iterdir():  # files beside the participant folders (the generator's truth table, a README)
        if extra.is_file() and extra.name != "participants.tsv":
            shutil.copy2(extra, dst / extra.name)
    (dst / "participants.tsv").write_text("\n".join(out) + "\n", encoding="utf-8")
    return len(out) - 1


def per_rule_times(benchmarks: Path) -> dict[str, dict[str, float]]:
    """Summed wall ``s`` and ``cpu_time`` [s] and the number of jobs per rule, from the benchmark files."""
    out: dict[str, dict[str, float]] = defaultdict(lambda: {"jobs": 0, "wall_s": 0.0, "cpu_s": 0.0})
    for f in sorted(benchmarks.rglob("*.tsv")):
        rel = f.relative_to(benchmarks)
        rule = rel.parts[0] if len(rel.parts) > 1 else f.stem
        with f.open(encoding="utf-8") as fh:
            for row in csv.DictReader(fh, delimiter="\t"):
                r = out[rule]
                r["jobs"] += 1
                r["wall_s"] += float(row["s"])
                r["cpu_s"] += float(row.get("cpu_time") or 0.0)
    return {k: {kk: round(vv, 2) for kk, vv in v.items()} for k, v in sorted(out.items())}


def _snakemake(repo: Path, logs: Path, results: Path, cores: int) -> tuple[float, subprocess.CompletedProcess]:
    bin_dir = Path(sys.executable).parent
    env = dict(os.environ)
    env["PATH"] = f"{bin_dir}{os.pathsep}{env.get('PATH', '')}"
    cmd = [str(bin_dir / "snakemake"), "--cores", str(cores), "--nolock", "--quiet", "--directory", str(repo),
           "--config", f"logs={logs}", f"results={results}"]
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, cwd=repo, env=env, capture_output=True, text=True)
    return time.perf_counter() - t0, proc


def run(repo: Path | None = None, scales: tuple[int, ...] = (1, 4), cores: int = 2,
        scratch: Path | None = None, keep: Path | None = None) -> dict[str, Any]:
    """Clean-run and no-op wall time [s] per cohort scale, with the per-rule split (see the module doc);
    ``keep``: a folder to move each scale's results folder into (``<keep>/x<k>``), e.g. to compare outputs."""
    repo = Path(repo or Path.cwd()).resolve()
    if not (repo / "workflow" / "Snakefile").is_file():
        raise CarefulnessError(f"{repo}: no Snakefile here; run the workflow bench from the repository")
    out: dict[str, Any] = {"what": "wall time of the workflow from an empty results folder and of a no-op rerun, "
                                   "per cohort scale (every participant k times), with the per-rule job time",
                           "cores": cores, "scales": {}}
    with tempfile.TemporaryDirectory(dir=scratch) as tmp:
        for k in scales:
            base = Path(tmp) / f"x{k}"
            logs, results = base / "logs", base / "results"
            n = scaled_cohort(repo / "logs", logs, k)
            load0 = os.getloadavg()
            clean_s, proc = _snakemake(repo, logs, results, cores)
            if proc.returncode != 0:
                raise CarefulnessError(f"{repo}: the workflow failed at scale {k}: {proc.stderr[-2000:]}")
            noop_s, proc = _snakemake(repo, logs, results, cores)
            if proc.returncode != 0:
                raise CarefulnessError(f"{repo}: the no-op rerun failed at scale {k}: {proc.stderr[-2000:]}")
            rules = per_rule_times(results / "benchmarks")
            out["scales"][str(k)] = {
                "participants": n, "clean_s": round(clean_s, 1), "noop_s": round(noop_s, 2),
                "job_wall_s": round(sum(r["wall_s"] for r in rules.values()), 1),
                "job_cpu_s": round(sum(r["cpu_s"] for r in rules.values()), 1),
                "per_rule": rules, "load_average_start": [round(x, 2) for x in load0],
                "load_average_end": [round(x, 2) for x in os.getloadavg()],
            }
            if keep is not None:
                Path(keep).mkdir(parents=True, exist_ok=True)
                shutil.move(str(results), str(Path(keep) / f"x{k}"))
    return out
