"""Output folders: a run writes everything or nothing, and never deletes foreign files.

A run folder holds a marker file listing what the run wrote. A later run may
replace exactly those entries; a folder holding anything else is refused
(exit status 2), so ``--out .`` or ``--out`` onto a folder with the user's
own files cannot delete them.
"""

from __future__ import annotations

import json
import os
import shutil
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from energy_sim.exceptions import OutputError
from energy_sim.io.atomic import umask

#: File that marks a folder as an energy_sim run folder and lists its outputs.
RUN_MARKER = ".energy_sim_run"
_TMP_PREFIX = ".energy_sim_tmp."
_OLD_PREFIX = ".energy_sim_old."


def _manifest(target: Path) -> set[str]:
    """Names an earlier run wrote into ``target`` (empty set: no marker)."""
    marker = target / RUN_MARKER
    if not marker.is_file():
        return set()
    lines = marker.read_text(encoding="utf-8").splitlines()
    return {ln.strip() for ln in lines[1:] if ln.strip() and "/" not in ln}


def check_output_dir(target: Path) -> Path:
    """The absolute output folder, if writing it cannot destroy foreign files.

    Allowed: a folder that does not exist, an empty one, or an earlier run's
    folder holding nothing but what that run wrote (its marker's list).
    Raises :class:`OutputError` otherwise.
    """
    target = Path(target).expanduser().resolve()
    if target.parent == target:
        raise OutputError(f"--out {target}: cannot write a run into the file-system root")
    if not target.exists():
        return target
    if not target.is_dir():
        raise OutputError(f"--out {target}: exists and is not a folder")
    # our own temporary folders (of this run, or left by a killed one) do not count
    entries = {
        p.name for p in target.iterdir() if not p.name.startswith((_TMP_PREFIX, _OLD_PREFIX))
    }
    if not entries:
        return target
    if RUN_MARKER not in entries:
        raise OutputError(
            f"--out {target}: folder exists and was not written by energy-sim "
            f"(no {RUN_MARKER}); refusing to replace it — choose a new or empty folder"
        )
    foreign = sorted(entries - _manifest(target) - {RUN_MARKER})
    if foreign:
        shown = ", ".join(foreign[:5]) + (", ..." if len(foreign) > 5 else "")
        raise OutputError(
            f"--out {target}: folder holds files energy-sim did not write ({shown}); "
            "refusing to replace it — move them or choose another folder"
        )
    return target


@contextmanager
def atomic_output_dir(target: Path) -> Iterator[Path]:
    """Yield a fresh temporary folder; on success its files become ``target``'s.

    The temporary folder lies inside ``target`` if it exists (same file
    system, also for a mount point), else beside it. On success an earlier
    run's entries are moved aside, the new ones moved in and the old ones
    deleted; on any failure the earlier run is restored and nothing new stays.
    """
    target = check_output_dir(target)
    existed = target.exists()
    created: list[Path] = []
    try:
        if not existed:
            for parent in reversed(target.parents):
                if not parent.exists():
                    parent.mkdir()
                    created.append(parent)
        tmp = Path(tempfile.mkdtemp(prefix=_TMP_PREFIX, dir=target if existed else target.parent))
    except OSError as exc:
        _remove_dirs(created)
        raise OutputError(f"--out {target}: cannot create the output folder ({exc})") from None
    try:
        tmp.chmod(0o777 & ~umask())  # mkdtemp makes 0700; users share run folders
        yield tmp
        names = sorted(p.name for p in tmp.iterdir())
        _write_marker(tmp, names)
        if existed:
            _swap_into(target, tmp, names)
        else:
            tmp.rename(target)
    except OSError as exc:
        _remove(tmp)
        _remove_dirs(created)
        raise OutputError(f"--out {target}: writing the outputs failed ({exc})") from None
    except BaseException:
        _remove(tmp)
        _remove_dirs(created)
        raise


def _swap_into(target: Path, tmp: Path, names: list[str]) -> None:
    """Replace the earlier run's entries in ``target`` by ``tmp``'s, restorably."""
    check_output_dir(target)  # again: nothing foreign appeared while we computed
    old = Path(tempfile.mkdtemp(prefix=_OLD_PREFIX, dir=target))
    moved_old: list[str] = []
    moved_new: list[str] = []
    try:
        for name in sorted(_manifest(target) | {RUN_MARKER}):
            if (target / name).exists() or (target / name).is_symlink():
                os.replace(target / name, old / name)
                moved_old.append(name)
        for name in [*names, RUN_MARKER]:
            os.replace(tmp / name, target / name)
            moved_new.append(name)
    except BaseException:
        for name in moved_new:
            _remove(target / name)
        for name in moved_old:
            os.replace(old / name, target / name)
        _remove(old)
        raise
    _remove(old)
    _remove(tmp)


def _write_marker(folder: Path, names: list[str]) -> None:
    lines = ["energy_sim run folder; a later run replaces exactly these entries:", *names]
    (folder / RUN_MARKER).write_text("\n".join(lines) + "\n", encoding="utf-8")


def _remove(path: Path) -> None:
    """Delete a file, a link (never its target) or a folder tree; ignore what is gone."""
    try:
        if path.is_symlink() or path.is_file():
            path.unlink()
        elif path.is_dir():
            shutil.rmtree(path)
    except FileNotFoundError:
        pass


def _remove_dirs(created: list[Path]) -> None:
    for d in reversed(created):
        try:
            d.rmdir()
        except OSError:
            pass


def write_json(path: Path, data: dict[str, Any]) -> None:
    """Write ``data`` as indented JSON (finite floats only)."""
    path.write_text(json.dumps(data, indent=2, allow_nan=False) + "\n", encoding="utf-8")
