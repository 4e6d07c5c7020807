"""Issue 15, deliver 1: a run killed at any instant never loses or corrupts a result.

Two kinds of kill:

* **Every instant of the writer.** A forked child writes result B over result
  A with :func:`energy_sim.report.output.atomic_output_dir` and dies with
  ``os._exit`` (no clean-up, like SIGKILL) at the k-th executed line of the
  writer (:mod:`energy_sim.report.output`), for every k. The
  folder must then hold exactly A or exactly B — at once where the swap is an
  atomic exchange or rename, after the next run's recovery where it is a
  journaled in-place swap — and the next check leaves no leftovers. (A kill
  inside a ``shutil.rmtree`` it calls leaves a partly deleted leftover folder,
  which is cleaned by its name like a whole one.)
* **Real SIGKILLs** of the command line at seeded random instants of its run.
"""

from __future__ import annotations

import os
import random
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from energy_sim.report import output
from energy_sim.report.output import RUN_MARKER, atomic_output_dir, check_output_dir

A = {"results.json": "result A", "report.txt": "report A", "only_in_a.txt": "a"}
B = {"results.json": "result B", "report.txt": "report B", "only_in_b.csv": "b"}
TRACED = {output.__file__}
KILLED = 137


def _write(target: Path, files: dict[str, str]) -> None:
    with atomic_output_dir(target) as tmp:
        for name, text in files.items():
            (tmp / name).write_text(text)


def _content(target: Path) -> dict[str, str] | None:
    """The result files of ``target`` (marker excluded), or None if it does not exist."""
    if not target.exists():
        return None
    names = sorted(p.name for p in target.iterdir())
    assert RUN_MARKER in names, names
    return {n: (target / n).read_text() for n in names if n != RUN_MARKER}


def _leftovers(target: Path) -> list[str]:
    inside = [p.name for p in target.iterdir() if p.name.startswith(".energy_sim_")]
    inside = [n for n in inside if n != RUN_MARKER]
    beside = [p.name for p in target.parent.iterdir() if ".energy_sim_tmp." in p.name]
    return inside + beside


def _run_child(target: Path, kill_at: int, mode: str) -> tuple[int, int]:
    """Fork; the child writes B and dies at traced line ``kill_at``. (exit status, lines run)."""
    read_fd, write_fd = os.pipe()
    pid = os.fork()
    if pid == 0:  # the child: never returns into pytest
        try:
            os.close(read_fd)
            count = 0

            def tracer(frame, event, arg):
                nonlocal count
                if frame.f_code.co_filename not in TRACED:
                    return None
                if event == "line":
                    count += 1
                    if count == kill_at:
                        os._exit(KILLED)
                return tracer

            if mode == "in_place":
                os.chdir(target)
            if mode == "no_exchange":
                output._exchange = lambda a, b: False
            sys.settrace(tracer)
            _write(target, B)
            sys.settrace(None)
            os.write(write_fd, str(count).encode())
            os._exit(0)
        except BaseException:
            os._exit(3)
    os.close(write_fd)
    _, status = os.waitpid(pid, 0)
    with os.fdopen(read_fd) as fh:
        lines = int(fh.read() or 0)
    return os.waitstatus_to_exitcode(status), lines


@pytest.mark.parametrize("mode", ["exchange", "first_run", "in_place", "no_exchange"])
def test_killed_at_every_line_of_the_writer(tmp_path, mode, monkeypatch):
    # a process kill, not a power cut: the page cache survives, so the syncs
    # (the writer's defence against power cuts) only cost time here
    monkeypatch.setattr(os, "fsync", lambda fd: None)
    target = tmp_path / "out"

    def fresh() -> None:
        if target.exists():
            shutil.rmtree(target)
        for p in tmp_path.iterdir():
            shutil.rmtree(p)
        if mode != "first_run":
            _write(target, A)

    fresh()
    status, total = _run_child(target, kill_at=-1, mode=mode)  # never killed: count the lines
    assert status == 0 and total > 20 and _content(target) == B
    atomic = mode in ("exchange", "first_run")
    before = None if mode == "first_run" else A
    for k in range(1, total + 1):
        fresh()
        status, _ = _run_child(target, kill_at=k, mode=mode)
        assert status in (KILLED, 0), (k, status)  # 0: this run took fewer lines
        if atomic:  # an atomic exchange/rename: A or B at every instant, no recovery needed
            assert _content(target) in (before, B), k
        check_output_dir(target)  # the next run's check: recovers, cleans, never refuses
        assert _content(target) in (before, B), k
        if target.exists():
            assert _leftovers(target) == [], (k, _leftovers(target))
            _write(target, A)  # and the next run into the folder succeeds
            assert _content(target) == A and _leftovers(target) == []


def _cli(args: list[str]) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, "-m", "energy_sim.run", *args, "--quiet"],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
    )


def test_sigkill_of_the_command_line_at_random_instants(repo_root, tmp_path):
    """A result in place stays complete and recognised through SIGKILLs of later runs."""
    text = (repo_root / "scenarios" / "cartesian_axis.yaml").read_text()
    text = text.replace("../mjcf/", f"{repo_root}/mjcf/").replace("points: 27", "points: 5")
    text = text.replace("points: 26", "points: 5")
    scenario = tmp_path / "axis.yaml"
    scenario.write_text(text)
    out = tmp_path / "runs" / "axis"
    t0 = time.monotonic()
    assert _cli([str(scenario), "--out", str(out)]).wait(timeout=300) == 0
    duration = time.monotonic() - t0
    reference = {p.name: p.read_bytes() for p in out.iterdir()}
    rng = random.Random(15)
    for _ in range(4):
        proc = _cli([str(scenario), "--out", str(out)])
        time.sleep(rng.uniform(0.5, 1.1) * duration)
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=60)
        check_output_dir(out)  # recognised (never refused as foreign) and cleaned
        files = {p.name: p.read_bytes() for p in out.iterdir()}
        assert set(files) == set(reference), sorted(files)
        assert files["results.json"] == reference["results.json"]  # deterministic: same bytes
        assert [p.name for p in out.parent.iterdir()] == ["axis"]
