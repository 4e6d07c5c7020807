"""Packaging: public API, no heavy imports at import time, one CLI entry."""

from __future__ import annotations

import subprocess
import sys

import tomllib

import energy_sim


def test_all_names_exist():
    assert isinstance(energy_sim.__all__, tuple)
    for name in energy_sim.__all__:
        assert hasattr(energy_sim, name), name


def test_import_does_not_pull_rerun_or_matplotlib():
    code = (
        "import sys, energy_sim, energy_sim.run, energy_sim.scenario\n"
        "bad = [m for m in ('rerun', 'matplotlib', 'dm_control') if m in sys.modules]\n"
        "print(','.join(bad))"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert proc.stdout.strip() == ""


def test_console_script_is_the_run_module(repo_root):
    meta = tomllib.loads((repo_root / "pyproject.toml").read_text())
    assert meta["project"]["scripts"]["energy-sim"] == "energy_sim.cli:console_main"
    assert meta["project"]["version"] == energy_sim.__version__
    assert "test" in meta["project"]["optional-dependencies"]


def test_exception_tree():
    assert issubclass(energy_sim.ScenarioError, energy_sim.EnergySimError)
    assert issubclass(energy_sim.ParameterError, ValueError)


def test_ci_runs_exactly_the_readme_test_command(repo_root):
    import re

    ci = (repo_root / ".ci" / "run").read_text()
    cmd = re.search(r"^TEST_CMD='(.+)'$", ci, re.M).group(1)
    readme = (repo_root / "README.md").read_text()
    blocks = re.findall(r"```sh\n(.+?)\n```", readme, re.S)
    assert cmd in blocks[:2], "the README quick start's second command is the CI test command"
    assert "venv" in ci and "python -m energy_sim.run scenarios/" in blocks[0]


def test_models_ship_inside_the_package(repo_root):
    """energy_sim/mjcf (a link in the checkout, a copy in a wheel) holds every model."""
    from pathlib import Path

    pkg = Path(energy_sim.__file__).parent / "mjcf"
    for rel in ("cartesian_axis/scene.xml", "kr210/kr210.xml", "kr210/scene.xml", "cell/cell.xml"):
        assert (pkg / rel).is_file(), rel
    meta = tomllib.loads((repo_root / "pyproject.toml").read_text())
    assert "*/*.xml" in meta["tool"]["setuptools"]["package-data"]["energy_sim.mjcf"]
    from energy_sim.paths import mjcf_dir

    assert mjcf_dir() == (repo_root / "mjcf").resolve()


def test_bundled_scenarios_ship_inside_the_package(repo_root):
    """energy_sim/bundled_scenarios (a link in the checkout) holds scenarios/ for the envs."""
    from energy_sim.exceptions import ModelError
    from energy_sim.paths import bundled_scenario, scenarios_dir

    assert scenarios_dir() == (repo_root / "scenarios").resolve()
    for name in ("welding_cell.yaml", "cartesian_axis.yaml", "kr210_spot_welding.yaml"):
        assert bundled_scenario(name) == (repo_root / "scenarios" / name).resolve()
    meta = tomllib.loads((repo_root / "pyproject.toml").read_text())
    assert meta["tool"]["setuptools"]["package-data"]["energy_sim.bundled_scenarios"] == ["*.yaml"]
    import pytest

    with pytest.raises(ModelError, match=r"nope.yaml: bundled scenario not found; available: "):
        bundled_scenario("nope.yaml")
