"""The processes' wait for a CPU, read from a hand-made /proc, and how a wall-time bound is
judged with it (a drill's recovery less what the machine's load added)."""

from __future__ import annotations

import os
from pathlib import Path

from match_runner.drills.cpu_wait import CpuWait, process_wait
from match_runner.drills.rows import cpu_waited, within_bound


def _thread(proc: Path, pid: int, tid: int, wait_ns: int) -> None:
    task = proc / str(pid) / "task" / str(tid)
    task.mkdir(parents=True, exist_ok=True)
    (task / "schedstat").write_text(f"123456 {wait_ns} 42\n")


def test_the_wait_of_every_thread_is_summed(tmp_path: Path) -> None:
    _thread(tmp_path, 10, 10, 1_500_000_000)
    _thread(tmp_path, 10, 11, 500_000_000)
    assert process_wait(10, tmp_path) == 2.0
    assert process_wait(99, tmp_path) is None  # no such process


def test_this_process_has_a_schedstat() -> None:
    wait = process_wait(os.getpid())
    assert wait is not None and wait >= 0.0


def test_a_window_takes_the_samples_around_it_and_an_ended_process_keeps_its_wait(
    tmp_path: Path,
) -> None:
    cpu = CpuWait(proc=tmp_path)
    _thread(tmp_path, 1, 1, 1_000_000_000)
    _thread(tmp_path, 2, 2, 0)
    cpu.sample([1, 2], wall=100.0)
    _thread(tmp_path, 2, 2, 3_000_000_000)
    cpu.sample([1, 2], wall=101.0)
    (tmp_path / "1" / "task" / "1" / "schedstat").unlink()  # process 1 ended
    _thread(tmp_path, 3, 3, 2_000_000_000)  # a restarted one
    cpu.sample([1, 2, 3], wall=102.0)
    assert cpu.waited(100.0, 101.0) == 3.0
    assert cpu.waited(100.5, 101.5) == 5.0  # from the sample before to the one after
    assert cpu.waited(100.0, 200.0) == 5.0  # past the last sample: up to it
    assert CpuWait(proc=tmp_path).waited(0.0, 1.0) is None


def test_a_wall_time_bound_is_judged_less_the_wait() -> None:
    assert within_bound(4.0, 5.0) and not within_bound(6.0, 5.0)
    assert within_bound(6.0, 5.0, waited=1.5) and not within_bound(7.0, 5.0, waited=1.5)
    assert not within_bound(None, 5.0, waited=10.0)  # a link that never came back is no recovery
    assert cpu_waited(None, 1.0, 2.0) is None
    cpu = CpuWait(samples=[(0.0, 1.0), (3.0, 2.5)])
    assert cpu_waited(cpu, 0.0, 3.0) == 1.5
    assert cpu_waited(cpu, None, 3.0) is None
