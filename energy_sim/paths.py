"""Where the hand-written MJCF files live.

In a checkout, ``energy_sim/mjcf`` is a link to the repository's top-level
``mjcf/`` folder; an installed wheel carries a copy of it at the same place
(``pyproject.toml`` package data). Both are found the same way.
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
