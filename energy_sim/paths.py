"""Where the hand-written MJCF files live: the repository's ``mjcf/`` folder."""

from __future__ import annotations

from pathlib import Path

from energy_sim.exceptions import ModelError


def mjcf_dir() -> Path:
    """The repository's ``mjcf/`` folder, next to the ``energy_sim`` package.

    Raises :class:`ModelError` naming the path it looked at if it is missing
    (e.g. a wheel installed without the model files).
    """
    path = Path(__file__).resolve().parent.parent / "mjcf"
    if not path.is_dir():
        raise ModelError(f"{path}: MJCF folder not found (expected next to the energy_sim package)")
    return path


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
