"""Shared fixtures: repository paths and the bundled Cartesian axis."""

from __future__ import annotations

import contextlib
import os
import signal
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

REPO = Path(__file__).resolve().parent.parent

# Hypothesis: few examples by default (the suite stays fast), many with
# HYPOTHESIS_PROFILE=thorough (before a release, or to search after a change).
try:
    from hypothesis import settings as _hypothesis_settings
except ImportError:  # hypothesis is in the test extra; its tests skip without it
    pass
else:
    _hypothesis_settings.register_profile("default", max_examples=8)
    _hypothesis_settings.register_profile("thorough", max_examples=300)
    _hypothesis_settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE") or "default")


@pytest.fixture(scope="session")
def repo_root() -> Path:
    return REPO


@pytest.fixture(scope="session")
def axis_scene() -> Path:
    return REPO / "mjcf" / "cartesian_axis" / "scene.xml"


@pytest.fixture()
def axis(axis_scene):
    from energy_sim.axis.model import CartesianAxis

    return CartesianAxis(axis_scene)


def assert_close(actual, expected, rtol: float, atol: float = 0.0, what: str = "") -> None:
    """Approx-equal helper whose failure prints both sides and the worst error."""
    a, e = np.asarray(actual, dtype=float), np.asarray(expected, dtype=float)
    err = np.abs(a - e)
    tol = atol + rtol * np.abs(e)
    if not np.all(err <= tol):
        k = int(np.argmax(err - tol))
        raise AssertionError(
            f"{what}: actual {a.flat[k]!r} vs expected {e.flat[k]!r} "
            f"(abs err {err.flat[k]:.3e}, allowed {tol.flat[k]:.3e}, rtol={rtol}, atol={atol})"
        )


def cli_keeping_results(args: list[str]) -> tuple[int, list[tuple]]:
    """Run the command line in-process (``--quiet``) and keep what it computed: the
    ``(setup, result)`` of every ``<Kind>Setup.run`` it called. Tests that compare the
    CLI's files with the simulation compare them with the very run that wrote them
    (no second run: the run's determinism has tests of its own)."""
    from energy_sim.axis.study import AxisSetup
    from energy_sim.cell.study import CellSetup
    from energy_sim.cli import main
    from energy_sim.robot.setup import RobotSetup

    kept: list[tuple] = []
    with pytest.MonkeyPatch.context() as mp:
        for cls in (AxisSetup, CellSetup, RobotSetup):

            def run(self, *args, _real=cls.run, **kwargs):
                result = _real(self, *args, **kwargs)
                kept.append((self, result))
                return result

            mp.setattr(cls, "run", run)
        rc = main([*args, "--quiet"])
    return rc, kept


class Hang(Exception):
    """A block ran past its :func:`no_hang` limit. Not an ``OSError`` (as ``TimeoutError``
    is): the package turns ``OSError`` into clean one-line refusals, which would hide it."""


@contextlib.contextmanager
def no_hang(seconds: int) -> Iterator[None]:
    """Fail the block with :class:`Hang` (instead of hanging forever) after ``seconds``."""

    def alarm(signum, frame):
        raise Hang(f"took more than {seconds} s (a hang)")

    previous = signal.signal(signal.SIGALRM, alarm)
    signal.alarm(seconds)
    try:
        yield
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, previous)


def step_and_check_warnings(model, hold: bool, seconds: float = 1.0, key: int = 0):
    """Step from keyframe ``key`` (or qpos0); fail on any MuJoCo warning; return the data.

    hold: ctrl = (bias − passive)/gear each step (gravity and balancer held by the motors).
    """
    import mujoco

    data = mujoco.MjData(model)
    if model.nkey:
        mujoco.mj_resetDataKeyframe(model, data, key)
    gear = model.actuator_gear[:, 0]
    dofs = model.jnt_dofadr[model.actuator_trnid[:, 0]]
    for _ in range(round(seconds / model.opt.timestep)):
        if hold:
            mujoco.mj_forward(model, data)
            data.ctrl[:] = (data.qfrc_bias - data.qfrc_passive)[dofs] / gear
        mujoco.mj_step(model, data)
    warned = {
        mujoco.mjtWarning(i).name: data.warning[i].number
        for i in range(len(data.warning))
        if data.warning[i].number
    }
    assert not warned, f"MuJoCo warnings after {seconds} s: {warned}"
    assert np.all(np.isfinite(data.qpos))
    return data


def load_script(repo_root, name: str):
    """Import ``scripts/<name>.py`` as a module (the scripts are not a package)."""
    import importlib.util
    import sys

    spec = importlib.util.spec_from_file_location(name, repo_root / "scripts" / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)
    return module
