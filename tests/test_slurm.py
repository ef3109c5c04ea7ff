"""The workflow on a real SLURM cluster, through workflow/profiles/slurm and snakemake-executor-plugin-slurm.

A single-node cluster from Debian's ``slurm-wlm`` (``slurmctld`` and ``slurmd``
on this machine, ``AuthType=auth/none``, so no munge key is needed) is started
for the test; the workflow runs on a small cohort (p01, handover, the training
participant, and p07, pick and place, with the robot) once with the SLURM
profile and once locally, and every output file (Parquet, CSV, MCAP, JSON,
TSV; not the logs, the benchmark timings or the .rrd and .rbl files, whose ids
Rerun stamps) must be byte-identical, and every recording hold the same ids
and values (``carefulness.record.compare_rrd``).

The cluster needs root (slurmd starts the jobs as their user) and the
packages (``.ci/run`` installs them: ``apt-get install slurm-wlm``); without
them the test is skipped, saying so. The executor plugin clears the
``SLURM_*`` environment before calling ``srun`` inside a job, so the cluster's
configuration must be at the default path ``/etc/slurm/slurm.conf``: the test
writes it there only when no configuration exists, and removes it afterwards
(a machine with its own SLURM configuration skips the test rather than have it
replaced). Takes a few minutes.
"""

from __future__ import annotations

import os
import shutil
import signal
import socket
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import pytest

from _workflow import SMALL, SPLIT
from carefulness.record import compare_rrd

REPO = Path(__file__).resolve().parents[1]
BIN = Path(sys.executable).parent
COHORT = ("p01", "p07")
SLURM_CONF = Path("/etc/slurm/slurm.conf")
#: The partition the profile submits to (workflow/profiles/slurm: default-resources.slurm_partition).
PARTITION = "standard"


def _why_not() -> str | None:
    """Why this machine cannot run the cluster, or None."""
    missing = [t for t in ("slurmctld", "slurmd", "sbatch", "squeue", "srun") if shutil.which(t) is None]
    if missing:
        return f"SLURM is not installed ({', '.join(missing)} missing; Debian: apt-get install slurm-wlm)"
    if os.geteuid() != 0:
        return "starting a SLURM cluster (slurmd) needs root"
    if SLURM_CONF.exists():
        return f"{SLURM_CONF} exists: this machine has its own SLURM configuration, which the test will not replace"
    return None


def _memory_mb() -> int:
    """The machine's memory [MB] (slurmd drains a node configured with more than it has)."""
    for line in Path("/proc/meminfo").read_text().splitlines():
        if line.startswith("MemTotal:"):
            return int(line.split()[1]) // 1024
    return 4000


def _config(state: Path, cpus: int) -> str:
    host = socket.gethostname()
    return "\n".join([
        "ClusterName=carefulness-test",
        "SlurmctldHost=localhost",
        "AuthType=auth/none",
        "CredType=cred/none",
        "SlurmUser=root",
        "SlurmdUser=root",
        f"StateSaveLocation={state / 'ctld'}",
        f"SlurmdSpoolDir={state / 'd'}",
        f"SlurmctldPidFile={state / 'slurmctld.pid'}",
        f"SlurmdPidFile={state / 'slurmd.pid'}",
        f"SlurmctldLogFile={state / 'slurmctld.log'}",
        f"SlurmdLogFile={state / 'slurmd.log'}",
        "SlurmctldPort=16817",
        "SlurmdPort=16818",
        "ProctrackType=proctrack/linuxproc",
        "TaskPlugin=task/none",
        "SelectType=select/cons_tres",
        "SelectTypeParameters=CR_Core",
        "SchedulerType=sched/builtin",
        "JobCompType=jobcomp/none",
        "AccountingStorageType=accounting_storage/none",
        "JobAcctGatherType=jobacct_gather/none",
        "MpiDefault=none",
        "ReturnToService=2",
        # squeue (no accounting database here) must still see finished jobs when the executor asks.
        "MinJobAge=3600",
        "KillWait=5",
        # Memory is not a consumable here (CR_Core), but a job asking for more than the node has is refused.
        f"NodeName=localhost NodeHostname={host} NodeAddr=127.0.0.1 CPUs={cpus} RealMemory={_memory_mb()} State=UNKNOWN",
        f"PartitionName={PARTITION} Nodes=localhost Default=YES MaxTime=INFINITE State=UP",
        "",
    ])


def _stop(pidfile: Path) -> None:
    try:
        pid = int(pidfile.read_text().strip())
    except (OSError, ValueError):
        return
    try:
        os.kill(pid, signal.SIGTERM)
    except ProcessLookupError:
        return
    for _ in range(50):
        try:
            os.kill(pid, 0)
        except ProcessLookupError:
            return
        time.sleep(0.1)
    os.kill(pid, signal.SIGKILL)


@pytest.fixture(scope="module")
def cluster(tmp_path_factory) -> Iterator[Path]:
    """A running single-node SLURM cluster (its state folder), stopped and unconfigured afterwards."""
    why = _why_not()
    if why:
        pytest.skip(why)
    state = tmp_path_factory.mktemp("slurm")
    (state / "ctld").mkdir()
    (state / "d").mkdir()
    SLURM_CONF.parent.mkdir(parents=True, exist_ok=True)
    SLURM_CONF.write_text(_config(state, os.cpu_count() or 1), encoding="utf-8")
    try:
        subprocess.run(["slurmctld", "-i"], check=True, timeout=60)
        subprocess.run(["slurmd", "-N", "localhost"], check=True, timeout=60)
        deadline = time.monotonic() + 60
        while True:
            out = subprocess.run(["sinfo", "-h", "-o", "%T", "-p", PARTITION], capture_output=True, text=True)
            if out.returncode == 0 and out.stdout.strip() in ("idle", "mixed", "allocated"):
                break
            if time.monotonic() > deadline:
                logs = "\n".join(p.read_text(errors="replace")[-2000:] for p in state.glob("*.log"))
                pytest.fail(f"the SLURM node did not come up: {out.stdout} {out.stderr}\n{logs}")
            time.sleep(0.5)
        yield state
    finally:
        _stop(state / "slurmd.pid")
        _stop(state / "slurmctld.pid")
        SLURM_CONF.unlink(missing_ok=True)


def _cohort(root: Path) -> Path:
    logs = root / "logs"
    logs.mkdir(parents=True)
    for p in COHORT:
        shutil.copytree(REPO / "logs" / p, logs / p)
    lines = (REPO / "logs" / "participants.tsv").read_text(encoding="utf-8").splitlines()
    rows = [lines[0]] + [ln for ln in lines[1:] if ln.split("\t")[0] in COHORT]
    (logs / "participants.tsv").write_text("\n".join(rows) + "\n", encoding="utf-8")
    return logs


def _snakemake(logs: Path, results: Path, *extra: str) -> subprocess.CompletedProcess:
    env = dict(os.environ)
    env["PATH"] = f"{BIN}{os.pathsep}{env.get('PATH', '')}"  # the rules (and the SLURM jobs) call the venv's tools
    targets = [str(results / "report" / "predictions.csv"), str(results / "robot" / "p07.parquet")]
    cmd = [str(BIN / "snakemake"), "--nolock", "--directory", str(REPO),
           "--config", f"logs={logs}", f"results={results}", SPLIT, *SMALL, *extra, "--", *targets]
    return subprocess.run(cmd, cwd=REPO, env=env, capture_output=True, text=True, timeout=1800)


def _outputs(results: Path) -> dict[str, bytes]:
    """Every output file by relative path, but the logs, the benchmark timings and the Rerun files (.rrd
    recordings, .rbl blueprints: Rerun stamps their chunks with time-based ids)."""
    out = {}
    for f in sorted(results.rglob("*")):
        rel = f.relative_to(results)
        if f.is_file() and rel.parts[0] not in ("logs", "benchmarks") and f.suffix not in (".rrd", ".rbl"):
            out[rel.as_posix()] = f.read_bytes()
    return out


def test_the_workflow_on_slurm_equals_a_local_run(cluster: Path, tmp_path: Path) -> None:
    logs = _cohort(tmp_path)
    local = _snakemake(logs, tmp_path / "local", "--cores", "2")
    assert local.returncode == 0, local.stderr[-3000:]
    slurm = _snakemake(
        logs, tmp_path / "slurm", "--workflow-profile", str(REPO / "workflow" / "profiles" / "slurm"),
        # this test cluster keeps no accounting database: no account to charge, job states from squeue
        "--slurm-no-account", "--slurm-status-command", "squeue", "--slurm-init-seconds-before-status-checks", "2",
        "--slurm-logdir", str(tmp_path / "slurm-logs"),
    )
    assert slurm.returncode == 0, slurm.stderr[-3000:]
    # the jobs really went through SLURM: sbatch job ids in the log, and squeue knows them as finished
    assert "Job " in slurm.stderr and "has been submitted with SLURM jobid" in slurm.stderr, slurm.stderr[-3000:]
    done = subprocess.run(["squeue", "-h", "-t", "all", "-o", "%T %k"], capture_output=True, text=True, check=True)
    states = done.stdout.split()
    assert states.count("COMPLETED") >= 8 and "FAILED" not in states, done.stdout  # ingest, ..., robot
    assert any("robot" in line for line in done.stdout.splitlines()), done.stdout
    a, b = _outputs(tmp_path / "local"), _outputs(tmp_path / "slurm")
    assert sorted(a) == sorted(b)
    assert "robot/p07.parquet" in a and "report/predictions.csv" in a and any(k.endswith(".mcap") for k in a)
    assert [k for k in a if a[k] != b[k]] == []
    # the recordings: the same ids and values (their bytes differ by Rerun's time-stamped row ids)
    rrds = sorted(p.relative_to(tmp_path / "slurm") for p in (tmp_path / "slurm" / "rrd").rglob("*.rrd"))
    assert sum(1 for p in rrds if p.parts[1] == "p07") == 20
    assert rrds == sorted(p.relative_to(tmp_path / "local") for p in (tmp_path / "local" / "rrd").rglob("*.rrd"))
    assert [str(p) for p in rrds if not compare_rrd(tmp_path / "local" / p, tmp_path / "slurm" / p)] == []
