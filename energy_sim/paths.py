"""Where the hand-written MJCF files and the bundled scenarios live.

In a checkout, ``energy_sim/mjcf`` is a link to the repository's top-level
``mjcf/`` folder; an installed wheel carries a copy of it at the same place
(``pyproject.toml`` package data). Both are found the same way. The bundled
scenarios (``scenarios/``, linked as ``energy_sim/bundled_scenarios``) ship the
same way, so that e.g. the Gymnasium environments find their default scenario
from an installed wheel; their relative ``model:`` paths (``../mjcf/...``)
resolve to the models in both layouts.
"""

from __future__ import annotations

from pathlib import Path

from energy_sim.exceptions import ModelError

_PACKAGE = Path(__file__).resolve().parent


def mjcf_dir() -> Path:
    """The ``mjcf/`` folder: inside the package, else next to it (a checkout).

    Raises :class:`ModelError` naming the paths it looked at if neither exists.
    """
    candidates = (_PACKAGE / "mjcf", _PACKAGE.parent / "mjcf")
    for path in candidates:
        if path.is_dir():
            return path.resolve()
    looked = " and ".join(str(p) for p in candidates)
    raise ModelError(f"MJCF folder not found at {looked} (reinstall the package)")


def mjcf_path(*parts: str) -> Path:
    """A file below ``mjcf/``, e.g. ``mjcf_path("kr210", "kr210.xml")``.

    Raises :class:`ModelError` naming the missing file.
    """
    if not parts:
        raise ModelError("mjcf_path() needs at least one path component, e.g. 'kr210/kr210.xml'")
    path = mjcf_dir().joinpath(*parts)
    if not path.is_file():
        raise ModelError(f"{path}: MJCF file not found")
    return path


def scenarios_dir() -> Path:
    """The bundled scenarios: ``energy_sim/bundled_scenarios`` (a link to the checkout's
    ``scenarios/``, a copy in a wheel), else ``scenarios/`` next to the package.

    Raises :class:`ModelError` naming the paths it looked at if neither exists.
    """
    candidates = (_PACKAGE / "bundled_scenarios", _PACKAGE.parent / "scenarios")
    for path in candidates:
        if path.is_dir():
            return path.resolve()
    looked = " and ".join(str(p) for p in candidates)
    raise ModelError(f"bundled scenarios not found at {looked} (reinstall the package)")


def bundled_scenario(name: str) -> Path:
    """A bundled scenario file, e.g. ``bundled_scenario("welding_cell.yaml")``.

    Raises :class:`ModelError` naming the missing file and the files there are.
    """
    folder = scenarios_dir()
    path = folder / name
    if not path.is_file():
        have = ", ".join(sorted(p.name for p in folder.glob("*.yaml")))
        raise ModelError(f"{path}: bundled scenario not found; available: {have}")
    return path
