"""numba's cache and the package: an edit of a file that compiled code reaches recompiles
the kernels that use it (numba alone checks only the cached function's own file)."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from energy_sim import jit

PACKAGE = Path(jit.__file__).resolve().parent

#: a cached kernel of dynamics/loads.py that calls friction_at of dynamics/friction.py
PROBE = (
    "import numpy as np\n"
    "from energy_sim.dynamics.loads import motor_loads_at\n"
    "one = np.ones((1, 1))\n"
    "tau, _ = motor_loads_at(0 * one, 0 * one, one, 1.0, np.array([3.0]), np.array([0.5]), "
    "np.array([1.0]))\n"
    "import energy_sim\n"
    "print(energy_sim.__file__)\n"
    "print(repr(float(tau[0, 0])), sum(motor_loads_at.stats.cache_hits.values()))\n"
)


def _copy(tmp_path: Path) -> Path:
    shutil.copytree(PACKAGE, tmp_path / "energy_sim", ignore=shutil.ignore_patterns("__pycache__"))
    return tmp_path / "energy_sim"


def _probe(root: Path) -> tuple[float, int]:
    """τ_m of the probe, run by a fresh interpreter on the package copy below ``root``, and
    whether its machine code came from the cache (1) or was compiled (0)."""
    env = dict(os.environ, PYTHONPATH=str(root))
    out = subprocess.run(
        [sys.executable, "-c", PROBE], cwd=root, env=env, capture_output=True, text=True, check=True
    )
    where, tau, hits = out.stdout.split()
    assert Path(where).resolve().is_relative_to(root.resolve()), where  # the copy, not main
    return float(tau), int(hits)


def test_the_package_stamp_is_installed_for_the_package_only():
    import numba.core.caching as caching

    from energy_sim.dynamics.loads import motor_loads_at

    assert jit.PACKAGE_STAMP  # on the numba versions the package is tested with
    locator = motor_loads_at._cache._impl.locator
    assert type(locator).__name__.startswith("Package")
    own, shared = locator.get_source_stamp()
    assert shared == jit.sources_stamp() and own  # numba's stamp of loads.py and the layers
    # a file outside the package keeps numba's own stamp
    impl = getattr(caching, "CacheImpl", None) or caching._CacheImpl
    ours = [c for c in impl._locator_classes if getattr(c, "_energy_sim_stamp", False)]
    assert len(ours) == 3 and all(c.from_function(len, __file__) is None for c in ours)


def test_the_stamp_covers_the_compiled_layers_only(tmp_path):
    root = _copy(tmp_path)
    before = jit.sources_stamp(root)
    assert before == jit.sources_stamp(PACKAGE)
    (root / "cli.py").write_text((root / "cli.py").read_text() + "\n# an edit\n")
    (root / "cell" / "study.py").write_text((root / "cell" / "study.py").read_text() + "\n#\n")
    assert jit.sources_stamp(root) == before  # cells, reports, the CLI: no recompile
    step = root / "drive" / "step.py"
    step.write_text(step.read_text() + "\n# an edit\n")
    assert jit.sources_stamp(root) != before


def test_an_edit_of_a_called_function_in_another_file_recompiles(tmp_path):
    """Run, edit friction_at (friction.py), run again: the cached motor_loads_at (loads.py)
    gives the new friction, not its stale machine code."""
    root = _copy(tmp_path)
    assert _probe(tmp_path) == (3.0 + 0.5, 0)  # K_c·sgn(v) + K_v·v at v = 1 rad/s, G = 1
    assert _probe(tmp_path) == (3.5, 1)  # from the cache
    friction = root / "dynamics" / "friction.py"
    text = friction.read_text()
    assert "    return K_c * sgn + K_v * v\n" in text
    friction.write_text(text.replace("return K_c * sgn + K_v * v", "return 2.0 * (K_c * sgn)"))
    assert _probe(tmp_path) == (6.0, 0)  # compiled again: the stale code is not used


def test_the_compiled_layers_are_the_import_layers_from_period_down_and_hold_all_compiled_code(
    repo_root,
):
    """COMPILED_LAYERS = pyproject's import-linter layers from energy_sim.period down, and
    no module above them compiles anything (its imports could reach outside the stamp)."""
    import re

    tomllib = pytest.importorskip("tomllib")  # Python >= 3.11

    config = tomllib.loads((repo_root / "pyproject.toml").read_text())
    (layers,) = [
        c["layers"] for c in config["tool"]["importlinter"]["contracts"] if c["type"] == "layers"
    ]
    below = layers[layers.index("energy_sim.period") :]
    names = {
        n.strip().removeprefix("energy_sim.") for layer in below for n in re.split("[|:]", layer)
    }
    stamped = {n.removesuffix(".py") for n in jit.COMPILED_LAYERS}
    assert stamped == names
    compiled = re.compile(r"\b(njit|structref|vectorize|guvectorize|cfunc|overload)\b")
    outside = [
        str(p.relative_to(PACKAGE))
        for p in PACKAGE.rglob("*.py")
        if p.relative_to(PACKAGE).parts[0].removesuffix(".py") not in stamped
        and compiled.search(p.read_text(encoding="utf-8"))
    ]
    assert outside == []
