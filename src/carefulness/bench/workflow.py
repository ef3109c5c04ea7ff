"""Time of the whole workflow: a clean run, a no-op rerun, and how it grows with the cohort.

``run(scales=(1, 4), cores=2)`` copies the logs into a scratch folder (at
scale k every participant folder appears k times, the copies under new ids
``<participant>x<i>``: the same trials, more participants; the training split
stays the original participants), runs snakemake from an empty results folder,
then again with nothing to do, and reads the per-rule ``benchmark:`` files
(wall and CPU seconds per job, summed per rule), and the CPU time of the
whole clean run as the kernel counts it for finished child processes
(``clean_cpu_s``: snakemake and every job, exact). The per-rule CPU seconds
are snakemake's samples: every second for a job's first 30 s, then every
30 s, so what a job uses after its last sample is not counted (a lower
bound, short by up to a second for a short job and by up to 30 s for a
long one); the wall seconds are exact. Needs the ``snakemake`` of this
environment; run from the repository.

``baseline=<checkout>`` also runs another checkout of the project (an earlier
commit, with its own ``.venv`` made by its ``./run``) on the same scaled logs,
in the same session, at the scales of ``baseline_scales``: its clean run
first, then this checkout's, so both meet the same machine. The robot stage's
cost per trial (its jobs' summed wall and CPU seconds over the trials in
``results/robot/*.parquet``) is reported for both and as a ratio: a claim
such as "the robot stage at a third of its cost" is then a measurement of
one machine, not a comparison of figures taken on different days.

In a clean run the robot jobs share the two cores with whatever else runs
(the model fits, the replays, snakemake itself), and the baseline's longer
jobs meet other neighbours than this checkout's. So at the scales of
``baseline_scales`` both checkouts also rerun the robot stage alone
(``robot_alone``: every robot job again, one at a time, ``--cores 1
--forcerun robot``): its cost per trial without neighbours, the wall seconds
of its jobs (exact) and the CPU seconds of that whole run (exact, snakemake's
own included).
"""

from __future__ import annotations

import csv
import os
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from collections import defaultdict
from pathlib import Path
from typing import Any

from carefulness.errors import CarefulnessError

__all__ = ["over_baseline", "per_rule_times", "robot_trials", "run", "scaled_cohort"]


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


def robot_trials(results: Path) -> int:
    """Trials the robot stage handled: the rows of ``results/robot/*.parquet`` (one per trial)."""
    import pyarrow.parquet as pq

    return sum(pq.ParquetFile(f).metadata.num_rows for f in sorted((results / "robot").glob("*.parquet")))


def _git_commit(repo: Path) -> str:
    proc = subprocess.run(["git", "-C", str(repo), "rev-parse", "--short", "HEAD"], capture_output=True, text=True)
    return proc.stdout.strip() if proc.returncode == 0 else "unknown"


def _snakemake(repo: Path, logs: Path, results: Path, cores: int,
               bin_dir: Path | None = None, extra: list[str] | None = None) -> tuple[float, subprocess.CompletedProcess]:
    bin_dir = bin_dir or Path(sys.executable).parent
    env = dict(os.environ)
    env["PATH"] = f"{bin_dir}{os.pathsep}{env.get('PATH', '')}"
    cmd = [str(bin_dir / "snakemake"), "--cores", str(cores), "--nolock", "--quiet", "--directory", str(repo),
           "--config", f"logs={logs}", f"results={results}", *(extra or [])]
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, cwd=repo, env=env, capture_output=True, text=True)
    return time.perf_counter() - t0, proc


def _children_cpu_s() -> float:
    """CPU seconds [user + system] of every finished child process of this one and of their descendants
    (the kernel's count, exact: what snakemake and all its jobs used once the run has ended)."""
    ru = resource.getrusage(resource.RUSAGE_CHILDREN)
    return ru.ru_utime + ru.ru_stime


def over_baseline(current: dict[str, Any], baseline: dict[str, Any]) -> dict[str, Any]:
    """This checkout's robot stage per trial (wall and CPU) and clean run over the baseline's, same scale."""
    def ratio(a: float | None, b: float | None) -> float | None:
        return round(a / b, 3) if a and b else None

    out = {"robot_per_trial_over_baseline": {key: ratio(current["robot_per_trial_s"][key],
                                                        baseline["robot_per_trial_s"][key])
                                             for key in ("wall", "cpu")},
           "clean_over_baseline": ratio(current["clean_s"], baseline["clean_s"])}
    if "robot_alone" in current and "robot_alone" in baseline:
        out["robot_alone_per_trial_over_baseline"] = {
            key: ratio(current["robot_alone"]["per_trial_s"][key], baseline["robot_alone"]["per_trial_s"][key])
            for key in ("wall", "cpu")}
    return out


def robot_alone_command(results: Path) -> list[str]:
    """The snakemake arguments that rerun every robot job (the outputs in ``results/robot``) and nothing else."""
    targets = [str(f) for f in sorted((results / "robot").glob("*.parquet"))]
    if not targets:
        raise CarefulnessError(f"{results}/robot: no robot outputs to rerun; run the workflow first")
    return ["--forcerun", "robot", "--", *targets]


def _robot_alone(repo: Path, logs: Path, results: Path, bin_dir: Path | None, what: str) -> dict[str, Any]:
    """The robot stage run again, alone and one job at a time: its cost per trial without neighbours."""
    cpu0 = _children_cpu_s()
    wall_s, proc = _snakemake(repo, logs, results, 1, bin_dir, robot_alone_command(results))
    cpu_s = _children_cpu_s() - cpu0
    if proc.returncode != 0:
        raise CarefulnessError(f"{repo}: the robot stage's rerun failed ({what}): {proc.stderr[-2000:]}")
    robot = per_rule_times(results / "benchmarks").get("robot", {"jobs": 0, "wall_s": 0.0})
    n = robot_trials(results)
    return {"what": "every robot job again, alone, one at a time (--cores 1 --forcerun robot)",
            "jobs": robot["jobs"], "run_s": round(wall_s, 1), "run_cpu_s": round(cpu_s, 1),
            "per_trial_s": {"wall": round(robot["wall_s"] / n, 4) if n else None,
                            "cpu": round(cpu_s / n, 4) if n else None}}


def _clean_and_noop(repo: Path, logs: Path, results: Path, cores: int, bin_dir: Path | None,
                    what: str, robot_alone: bool = False) -> dict[str, Any]:
    """One clean run and one no-op rerun of ``repo``'s workflow on ``logs``, with the per-rule split
    (and, with ``robot_alone``, the robot stage run again alone: :func:`_robot_alone`)."""
    load0 = os.getloadavg()
    cpu0 = _children_cpu_s()
    clean_s, proc = _snakemake(repo, logs, results, cores, bin_dir)
    clean_cpu_s = _children_cpu_s() - cpu0
    if proc.returncode != 0:
        raise CarefulnessError(f"{repo}: the workflow failed ({what}): {proc.stderr[-2000:]}")
    noop_s, proc = _snakemake(repo, logs, results, cores, bin_dir)
    if proc.returncode != 0:
        raise CarefulnessError(f"{repo}: the no-op rerun failed ({what}): {proc.stderr[-2000:]}")
    rules = per_rule_times(results / "benchmarks")
    robot = rules.get("robot", {"wall_s": 0.0, "cpu_s": 0.0})
    n_robot = robot_trials(results)
    out = {
        "clean_s": round(clean_s, 1), "clean_cpu_s": round(clean_cpu_s, 1), "noop_s": round(noop_s, 2),
        "job_wall_s": round(sum(r["wall_s"] for r in rules.values()), 1),
        "job_cpu_s": round(sum(r["cpu_s"] for r in rules.values()), 1),
        "robot_trials": n_robot,
        "robot_per_trial_s": {"wall": round(robot["wall_s"] / n_robot, 4) if n_robot else None,
                              "cpu": round(robot["cpu_s"] / n_robot, 4) if n_robot else None},
        "per_rule": rules, "load_average_start": [round(x, 2) for x in load0],
        "load_average_end": [round(x, 2) for x in os.getloadavg()],
    }
    if robot_alone:
        out["robot_alone"] = _robot_alone(repo, logs, results, bin_dir, what)
    return out


def run(repo: Path | None = None, scales: tuple[int, ...] = (1, 4), cores: int = 2,
        scratch: Path | None = None, keep: Path | None = None, baseline: Path | None = None,
        baseline_scales: tuple[int, ...] = (1,)) -> dict[str, Any]:
    """Clean-run and no-op wall time [s] per cohort scale, with the per-rule split (see the module doc);
    ``keep``: a folder to move each scale's results folder into (``<keep>/x<k>``), e.g. to compare outputs;
    ``baseline``: another checkout (with its ``.venv``) run on the same logs at ``baseline_scales``."""
    repo = Path(repo or Path.cwd()).resolve()
    if not (repo / "workflow" / "Snakefile").is_file():
        raise CarefulnessError(f"{repo}: no Snakefile here; run the workflow bench from the repository")
    base_bin = None
    if baseline is not None:
        baseline = Path(baseline).resolve()
        base_bin = baseline / ".venv" / "bin"
        if not (base_bin / "snakemake").is_file():
            raise CarefulnessError(f"{baseline}: no .venv/bin/snakemake; run `./run workflow --help` there first "
                                   "to install that checkout's environment")
        if not any((baseline / p).is_file() for p in ("workflow/Snakefile", "Snakefile")):
            raise CarefulnessError(f"{baseline}: not a checkout of the project (no Snakefile)")
    out: dict[str, Any] = {"what": "wall time of the workflow from an empty results folder and of a no-op rerun, "
                                   "per cohort scale (every participant k times), with the per-rule job time",
                           "cores": cores, "commit": _git_commit(repo), "scales": {}}
    if baseline is not None:
        out["baseline"] = {"what": "another checkout's workflow on the same logs, run in the same session just "
                                   "before this one's", "commit": _git_commit(baseline), "scales": {}}
    with tempfile.TemporaryDirectory(dir=scratch) as tmp:
        for k in scales:
            base = Path(tmp) / f"x{k}"
            logs, results = base / "logs", base / "results"
            n = scaled_cohort(repo / "logs", logs, k)
            if baseline is not None and k in baseline_scales:
                b = _clean_and_noop(baseline, logs, base / "baseline-results", cores, base_bin,
                                    f"baseline at scale {k}", robot_alone=True)
                out["baseline"]["scales"][str(k)] = {"participants": n, **b}
                shutil.rmtree(base / "baseline-results")
            with_alone = baseline is not None and k in baseline_scales
            out["scales"][str(k)] = s = {"participants": n, **_clean_and_noop(repo, logs, results, cores, None,
                                                                               f"scale {k}", with_alone)}
            if baseline is not None and k in baseline_scales:
                s.update(over_baseline(s, out["baseline"]["scales"][str(k)]))
            if keep is not None:
                Path(keep).mkdir(parents=True, exist_ok=True)
                shutil.move(str(results), str(Path(keep) / f"x{k}"))
    return out
