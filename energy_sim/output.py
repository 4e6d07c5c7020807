"""Atomic output folders: a run writes everything or nothing."""

from __future__ import annotations

import json
import shutil
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

#: File that marks a folder as an energy_sim run folder (safe to replace).
RUN_MARKER = ".energy_sim_run"


def check_output_dir(target: Path) -> Path:
    """The absolute output folder, if writing it cannot destroy foreign files.

    A run replaces ``target`` whole; that is allowed only if it does not exist,
    is empty, or holds the marker of an earlier energy_sim run. Raises
    :class:`~energy_sim.exceptions.OutputError` otherwise.
    """
    from energy_sim.exceptions import OutputError

    target = Path(target).expanduser().resolve()
    if target.exists():
        if not target.is_dir():
            raise OutputError(f"--out {target}: exists and is not a folder")
        if any(target.iterdir()) and not (target / RUN_MARKER).is_file():
            raise OutputError(
                f"--out {target}: folder exists and was not written by energy-sim "
                f"(no {RUN_MARKER}); refusing to replace it — choose a new or empty folder"
            )
    if target.parent == target:
        raise OutputError(f"--out {target}: cannot write a run into the file-system root")
    return target


@contextmanager
def atomic_output_dir(target: Path) -> Iterator[Path]:
    """Yield a fresh temporary folder beside ``target``; on success it replaces it.

    If the body raises, the temporary folder is removed and ``target`` is left
    as it was, so a failed run leaves no half-written output. ``target`` is
    checked with :func:`check_output_dir` first; the new folder gets the marker.
    """
    target = check_output_dir(target)
    target.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{target.name}.", dir=target.parent))
    try:
        tmp.chmod(0o777 & ~_umask())  # mkdtemp makes 0700; users share run folders
        (tmp / RUN_MARKER).write_text("energy_sim run folder\n", encoding="utf-8")
        yield tmp
        if target.exists():
            # an empty folder or an earlier run (check_output_dir): its contents
            # are replaced, the folder itself stays (it may be the working dir)
            for entry in target.iterdir():
                shutil.rmtree(entry) if entry.is_dir() else entry.unlink()
            for entry in tmp.iterdir():
                entry.rename(target / entry.name)
            tmp.rmdir()
        else:
            tmp.rename(target)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise


def write_json(path: Path, data: dict[str, Any]) -> None:
    """Write ``data`` as indented JSON (finite floats only)."""
    path.write_text(json.dumps(data, indent=2, allow_nan=False) + "\n", encoding="utf-8")


@contextmanager
def atomic_file(path: Path, newline: str | None = None) -> Iterator[Any]:
    """Open a text file that appears at ``path`` only once it is completely written.

    The temporary file gets the usual permissions (0666 less the umask), not
    mkstemp's 0600, since users read these files.
    """
    import os

    path = Path(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        os.chmod(tmp, 0o666 & ~_umask())
        with os.fdopen(fd, "w", encoding="utf-8", newline=newline) as fh:
            yield fh
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def _umask() -> int:
    import os

    mask = os.umask(0)
    os.umask(mask)
    return mask
