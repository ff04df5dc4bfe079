"""``rcll sweep`` through real matches on a dask LocalCluster, by the code path of ``--cluster``
(the cluster's address): a tiny sweep (two grid cells and one baseline run, one robot, 10 s of
lockstep exploration) that is interrupted mid-run, resumed with a run that fails (its port is
taken), and resumed again. Checked: only unfinished and failed runs are played again, finished
results stay as they were, and the CSV, the figures and the findings are written. Exact checks
only on what does not depend on machine load (which runs ended how, not their points)."""

from __future__ import annotations

import csv
import os
import socket
import threading
import time
from collections.abc import Iterator
from pathlib import Path

import pytest
from click.testing import CliRunner

from match_runner.sweep.cli import sweep
from match_runner.sweep.executor import execute, local_cluster
from match_runner.sweep.folder import SweepFolder
from match_runner.sweep.plan import SweepPlan
from match_runner.sweep.plots import BOX_FIGURES
from match_runner.sweep.run import PORT_SPAN, RunOptions
from tests.conftest import UNIT
from tests.support.free_ports import free_port_base

ROOT = Path(__file__).resolve().parents[2]
# a liveness bound only: at load average 50 (2 cores) the test took 9 min
pytestmark = [pytest.mark.network, pytest.mark.timeout(900 * UNIT)]
PLAN = SweepPlan(
    k_values=(0.5,), o_min_values=(0.0, 25.0), runs_per_cell=1, baseline_runs=1, robots=1,
    exploration_time=10.0,
)  # fmt: skip
PLAN_OPTIONS = ["--k", "0.5", "--o-min", "0,25", "--runs", "1", "--baseline-runs", "1",
                "--robots", "1", "--exploration-time", "10"]  # fmt: skip


@pytest.fixture(scope="module")
def cluster() -> Iterator[str]:
    """One single-worker cluster for the whole module: runs are played one after another."""
    with pytest.MonkeyPatch.context() as patch:
        patch.setenv("PYTHONPATH", os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]))
        with local_cluster(1) as address:
            yield address


def _stop_once_second_run_started(folder: SweepFolder, first_done: threading.Event) -> None:
    """Request the stop when a run started after the first result: an interruption mid-run."""
    deadline = time.monotonic() + 120 * UNIT
    while time.monotonic() < deadline:
        started = [p for p in folder.runs.glob("*/refbox.out")] if first_done.is_set() else []
        if len(started) >= 2:
            folder.request_stop()
            return
        time.sleep(0.1)


def test_a_sweep_is_interrupted_resumed_with_a_failure_and_resumed_again(
    tmp_path: Path, cluster: str
) -> None:
    base = free_port_base()
    folder = SweepFolder(tmp_path / "sweep")
    folder.open(PLAN)
    options = RunOptions(folder.root, port_base=base, startup_timeout=60 * UNIT)
    runs = PLAN.runs()

    # 1: stopped while the second run plays: one run kept, the interrupted one not recorded
    first_done = threading.Event()
    stopper = threading.Thread(target=_stop_once_second_run_started, args=(folder, first_done))
    stopper.start()
    kept = execute(cluster, PLAN, folder, options, on_result=lambda r: first_done.set())
    stopper.join()
    assert [r.status for r in kept] == ["ok"], [r.line() for r in kept]
    finished = kept[0].spec
    pending = folder.pending(PLAN)
    assert sorted(s.index for s in pending) == sorted(s.index for s in runs if s != finished)
    interrupted = [s for s in pending if folder.run_dir(s).exists()]
    assert len(interrupted) == 1 and folder.result(interrupted[0]) is None
    first_result = (folder.results / f"{finished.run_id}.json").read_bytes()

    # 2: resumed with the last pending run's teamserver port taken: it fails and is recorded
    blocked = max(pending, key=lambda s: s.index)
    args = ["--sweep-dir", str(folder.root), "--cluster", cluster, "--port-base", str(base),
            "--startup-timeout", str(60 * UNIT), *PLAN_OPTIONS]  # fmt: skip
    with socket.socket() as holder:
        holder.bind(("127.0.0.1", base + PORT_SPAN * blocked.index + 20))
        holder.listen()
        second = CliRunner().invoke(sweep, args)
    assert second.exit_code == 1, second.output
    failed = folder.result(blocked)
    assert failed is not None and failed.status == "failed" and "in use" in (failed.error or "")
    assert folder.pending(PLAN) == [blocked]
    assert (folder.results / f"{finished.run_id}.json").read_bytes() == first_result
    assert "2 of 3 runs done, 1 failed" in second.output

    # 3: resumed again: only the failed run is played, now to its end
    untouched = {s.run_id: (folder.results / f"{s.run_id}.json").read_bytes()
                 for s in runs if s != blocked}  # fmt: skip
    third = CliRunner().invoke(sweep, args)
    assert third.exit_code == 0, third.output
    retried = folder.result(blocked)
    assert retried is not None and retried.status == "ok" and retried.attempts == 2
    assert untouched == {
        run_id: (folder.results / f"{run_id}.json").read_bytes() for run_id in untouched
    }
    assert "1 to play" in third.output and "3/3" in third.output
    assert not folder.pending(PLAN)

    with (folder.root / "sweep.csv").open() as source:
        rows = list(csv.DictReader(source))
    assert [r["run_id"] for r in rows] == [s.run_id for s in runs]
    assert {r["status"] for r in rows} == {"ok"} and all(r["Rz"] != "" for r in rows)
    pictures = sorted((folder.root / "figures").glob("fig7_*.png"))
    assert len(pictures) == 2 + len(BOX_FIGURES) == 12
    assert all(p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" for p in pictures)
    findings = (folder.root / "findings.md").read_text()
    assert "| figure | thesis | ours | verdict |" in findings and "| 7.3 | acc_Z" in findings
