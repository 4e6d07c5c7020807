"""Output folders: a run's result appears whole or not at all, and nothing foreign is touched.

The guarantee (docs/reliability.md):

* A run writes its outputs into a fresh temporary folder beside the target (on
  the same file system), syncs every file and the folder to disk, and then
  makes it the target **in one atomic step**: a rename if the target does not
  exist, an atomic exchange of the two folders (Linux ``renameat2`` with
  ``RENAME_EXCHANGE``) if it holds an earlier result. Killed at any instant,
  the target holds either the complete earlier result or the complete new one.
* Where an atomic exchange is impossible — the target is the current working
  folder (``--out .``) or the file system does not support it — the new
  entries are moved in one by one under a journal written before the first
  move; a run killed during the swap leaves the journal, and the next run (or
  any check of the folder) completes the swap from it before doing anything
  else.
* Every run folder holds a marker (:data:`RUN_MARKER`) listing each entry the
  run wrote with its type, size and modification time. A later run replaces a
  folder only if it is empty or holds exactly those entries, unchanged: a
  user's file, or a user's folder standing where an output file was, makes the
  run refuse the target (exit status 2) before any computation.
* Leftovers of interrupted runs (temporary folders, the earlier result of an
  interrupted exchange) are recognised by their names and deleted by the next
  run into the same target.
"""

from __future__ import annotations

import ctypes
import errno
import json
import os
import shutil
import sys
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from energy_sim.exceptions import OutputError
from energy_sim.io.atomic import umask

#: File that marks a folder as an energy_sim run folder and lists its outputs.
RUN_MARKER = ".energy_sim_run"
#: Journal of an in-place swap (present only while one is in progress).
JOURNAL = ".energy_sim_swap"
_MARKER_HEAD = "energy_sim run folder; a later run replaces exactly these entries:"
_INSIDE_PREFIX = ".energy_sim_tmp."  # temporary folders inside a target (in-place mode)
_OLD_PREFIX = ".energy_sim_old."  # an earlier result being replaced in place
_PROBE_PREFIX = ".energy_sim_probe."  # empty folders of the writability check


def _sibling_prefix(target: Path) -> str:
    """Name prefix of the temporary folders beside ``target``."""
    return f".{target.name}.energy_sim_tmp."


# --- the marker ----------------------------------------------------------------------


def _identity(path: Path) -> str:
    """Type, size and modification time of an entry, as the marker records it."""
    st = path.lstat()
    kind = "file" if path.is_file() and not path.is_symlink() else "other"
    return f"{kind}\t{st.st_size}\t{st.st_mtime_ns}"


def _write_marker(folder: Path, names: list[str]) -> None:
    lines = [_MARKER_HEAD, *(f"{n}\t{_identity(folder / n)}" for n in names)]
    path = folder / RUN_MARKER
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    _fsync_file(path)


def _manifest(target: Path) -> dict[str, str] | None:
    """{name: identity} of what an earlier run wrote into ``target``; None: no valid marker."""
    marker = target / RUN_MARKER
    try:
        if not marker.is_file() or marker.is_symlink():
            return None
        lines = marker.read_text(encoding="utf-8").splitlines()
    except (OSError, UnicodeDecodeError):
        return None
    if not lines or lines[0] != _MARKER_HEAD:
        return None
    out = {}
    for line in lines[1:]:
        parts = line.split("\t")
        if len(parts) != 4 or "/" in parts[0] or parts[0] in ("", ".", ".."):
            return None
        out[parts[0]] = "\t".join(parts[1:])
    return out


# --- checks before a run ---------------------------------------------------------------


def check_output_dir(target: Path, _keep: Path | None = None) -> Path:
    """The absolute output folder, if writing it can destroy nothing foreign.

    Completes an interrupted in-place swap and deletes recognised leftovers of
    earlier runs first. Allowed: a folder that does not exist (its parent must
    be creatable and writable), an empty folder, or an earlier run's folder
    holding exactly the unchanged entries its marker lists. The folder that
    receives the outputs is checked to be writable. Raises
    :class:`OutputError` otherwise, naming the target.
    """
    target = Path(target).expanduser().absolute()
    target = target.parent.resolve() / target.name if target.name else target.resolve()
    if target.parent == target or not target.name or target.name in (".", ".."):
        raise OutputError(f"--out {target}: cannot write a run into the file-system root")
    if target.is_symlink():
        raise OutputError(f"--out {target}: is a symbolic link; give the folder itself")
    _recover(target, _keep)
    if not target.exists():
        _check_writable(_existing_ancestor(target.parent), target)
        return target
    if not target.is_dir():
        raise OutputError(f"--out {target}: exists and is not a folder")
    if not os.access(target, os.W_OK | os.X_OK):
        raise OutputError(f"--out {target}: folder is not writable")
    entries = {p.name for p in target.iterdir() if not p.name.startswith(_INSIDE_PREFIX)}
    if entries:
        manifest = _manifest(target)
        if manifest is None:
            raise OutputError(
                f"--out {target}: folder exists and was not written by energy-sim "
                f"(no valid {RUN_MARKER}); refusing to replace it — choose a new or empty folder"
            )
        foreign = sorted(entries - set(manifest) - {RUN_MARKER})
        changed = sorted(
            n
            for n, ident in manifest.items()
            if (target / n).exists() and _identity(target / n) != ident
        )
        if foreign or changed:
            what = ", ".join((foreign + [f"{n} (changed since the run)" for n in changed])[:5])
            raise OutputError(
                f"--out {target}: folder holds files energy-sim did not write ({what}); "
                "refusing to replace it — move them or choose another folder"
            )
    _check_writable(target if _in_place(target) else target.parent, target)
    return target


def _existing_ancestor(path: Path) -> Path:
    while not path.exists():
        if path.parent == path:
            break
        path = path.parent
    return path


def _check_writable(folder: Path, target: Path) -> None:
    """Refuse early (before computing) if ``folder`` cannot take a temporary folder."""
    if not folder.is_dir():
        raise OutputError(f"--out {target}: {folder} is not a folder")
    _remove_probes(folder)
    try:
        probe = Path(tempfile.mkdtemp(prefix=_PROBE_PREFIX, dir=folder))
        probe.rmdir()
    except OSError as exc:
        raise OutputError(
            f"--out {target}: cannot write into {folder} ({exc.strerror or exc})"
        ) from None


def _in_place(target: Path) -> bool:
    """The target must keep its inode: it is (or contains) the working folder."""
    try:
        cwd = Path.cwd().resolve()
    except OSError:
        return False
    return target.exists() and (cwd == target or target in cwd.parents)


# --- recovery of interrupted runs -------------------------------------------------------


def _recover(target: Path, keep: Path | None = None) -> None:
    """Finish an interrupted in-place swap; delete recognised leftovers of earlier runs.

    ``keep``: the running job's own temporary folder. One run at a time per
    output folder: a second run into the same folder at the same time would
    take the first one's temporary folder for a leftover.
    """
    parent = target.parent
    for folder in (target, parent):  # probes of a run killed while checking
        _remove_probes(folder)
    if target.is_dir() and (target / JOURNAL).is_file():
        _roll_forward(target)
    if target.is_dir():  # a journal being written when the run died: no swap had begun
        _remove_quietly(target / (JOURNAL + ".part"))
    leftovers: list[Path] = []
    if target.is_dir():
        leftovers += [
            p for p in target.iterdir() if p.name.startswith((_INSIDE_PREFIX, _OLD_PREFIX))
        ]
    if parent.is_dir():
        prefix = _sibling_prefix(target)
        leftovers += [p for p in parent.iterdir() if p.name.startswith(prefix)]
    for p in leftovers:
        if p != keep and p.is_dir() and not p.is_symlink():
            _remove_quietly(p)


def _roll_forward(target: Path) -> None:
    """Complete the in-place swap described by the journal in ``target``."""
    journal = target / JOURNAL
    try:
        plan = json.loads(journal.read_text(encoding="utf-8"))
        tmp, old = target / plan["tmp"], target / plan["old"]
        names, previous = list(plan["new"]), list(plan["previous"])
    except (OSError, ValueError, KeyError, TypeError):
        raise OutputError(
            f"--out {target}: the journal {JOURNAL} of an interrupted run is unreadable; "
            "remove it and the folder's hidden .energy_sim_* entries by hand"
        ) from None
    old.mkdir(exist_ok=True)
    new = set(names) | {RUN_MARKER}
    for name in sorted(set(previous) | {RUN_MARKER}):  # the earlier result moves aside
        here = target / name
        if not (here.exists() or here.is_symlink()):
            continue
        if name in new and not (tmp / name).exists():
            continue  # already the new entry (moved in before an interruption)
        os.replace(here, old / name)
    for name in [*names, RUN_MARKER]:  # the new result moves in, its marker last
        if (tmp / name).exists():
            os.replace(tmp / name, target / name)
    _fsync_dir(target)
    journal.unlink()
    _fsync_dir(target)
    _remove_quietly(old)
    _remove_quietly(tmp)


# --- the atomic output folder ----------------------------------------------------------


@contextmanager
def atomic_output_dir(target: Path) -> Iterator[Path]:
    """Yield a fresh temporary folder; on success its files become ``target``'s, atomically.

    On any failure (including KeyboardInterrupt) nothing new stays and the
    earlier result is untouched.
    """
    target = check_output_dir(target)
    existed = target.exists()
    in_place = existed and _in_place(target)
    created: list[Path] = []
    try:
        if not existed:
            for parent in reversed(target.parents):
                if not parent.exists():
                    parent.mkdir()
                    created.append(parent)
        where = target if in_place else target.parent
        prefix = _INSIDE_PREFIX if in_place else _sibling_prefix(target)
        tmp = Path(tempfile.mkdtemp(prefix=prefix, dir=where))
    except OSError as exc:
        _remove_dirs(created)
        raise OutputError(f"--out {target}: cannot create the output folder ({exc})") from None
    try:
        tmp.chmod(0o777 & ~umask())  # mkdtemp makes 0700; users share run folders
        yield tmp
        names = sorted(p.name for p in tmp.iterdir())
        for name in names:
            if not (tmp / name).is_file() or (tmp / name).is_symlink():
                raise OutputError(f"--out {target}: output {name!r} is not a plain file")
            _fsync_file(tmp / name)
        _write_marker(tmp, names)
        _fsync_dir(tmp)
        check_output_dir(target, _keep=tmp)  # again: nothing foreign appeared meanwhile
        if not target.exists():
            os.rename(tmp, target)  # atomic
            _fsync_dir(target.parent)
        elif not in_place and _exchange(tmp, target):
            _fsync_dir(target.parent)
            _remove_quietly(tmp)  # now the earlier result; a leftover is deleted next time
        else:
            _swap_in_place(target, tmp, names)
    except OSError as exc:
        _remove(tmp)
        _remove_dirs(created)
        raise OutputError(f"--out {target}: writing the outputs failed ({exc})") from None
    except BaseException:
        _remove(tmp)
        _remove_dirs(created)
        raise


def _swap_in_place(target: Path, tmp: Path, names: list[str]) -> None:
    """Move ``tmp``'s entries into ``target`` under a journal (see the module docstring).

    ``tmp`` must lie inside ``target``; a temporary folder beside it (when the
    exchange is unsupported) is moved inside first.
    """
    if tmp.parent != target:
        inside = Path(tempfile.mkdtemp(prefix=_INSIDE_PREFIX, dir=target))
        inside.rmdir()
        os.rename(tmp, inside)
        tmp = inside
    previous = sorted(_manifest(target) or {})
    old = Path(tempfile.mkdtemp(prefix=_OLD_PREFIX, dir=target))
    plan = {"tmp": tmp.name, "old": old.name, "new": names, "previous": previous}
    journal = target / JOURNAL
    partial = target / (JOURNAL + ".part")
    partial.write_text(json.dumps(plan), encoding="utf-8")
    _fsync_file(partial)
    os.replace(partial, journal)  # from here on, the swap is completed even if killed
    _fsync_dir(target)
    _roll_forward(target)


_LIBC: Any = None


def _exchange(a: Path, b: Path) -> bool:
    """Atomically exchange two folders (Linux renameat2 RENAME_EXCHANGE); False if unsupported."""
    global _LIBC
    if not sys.platform.startswith("linux"):
        return False
    if _LIBC is None:
        try:
            _LIBC = ctypes.CDLL(None, use_errno=True)
            _LIBC.renameat2.argtypes = (
                ctypes.c_int,
                ctypes.c_char_p,
                ctypes.c_int,
                ctypes.c_char_p,
                ctypes.c_uint,
            )
        except (OSError, AttributeError):
            _LIBC = False
    if _LIBC is False:
        return False
    at_fdcwd, rename_exchange = -100, 2
    rc = _LIBC.renameat2(at_fdcwd, os.fsencode(a), at_fdcwd, os.fsencode(b), rename_exchange)
    if rc == 0:
        return True
    err = ctypes.get_errno()
    if err in (errno.ENOSYS, errno.EINVAL, errno.ENOTSUP, errno.EOPNOTSUPP):
        return False
    raise OSError(err, os.strerror(err), str(b))


# --- small file-system helpers -----------------------------------------------------------


def _fsync_file(path: Path) -> None:
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def _fsync_dir(path: Path) -> None:
    try:
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_DIRECTORY", 0))
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass  # some file systems cannot sync a folder; the renames are still atomic
    finally:
        os.close(fd)


def _remove(path: Path) -> None:
    """Delete a file, a link (never its target) or a folder tree; ignore what is gone."""
    try:
        if path.is_symlink() or path.is_file():
            path.unlink()
        elif path.is_dir():
            shutil.rmtree(path)
    except FileNotFoundError:
        pass


def _remove_quietly(path: Path) -> None:
    """:func:`_remove` where a failure only leaves a leftover for the next run to delete."""
    try:
        _remove(path)
    except OSError:
        pass


def _remove_probes(folder: Path) -> None:
    """Delete empty probe folders left by a run killed during its writability check."""
    try:
        probes = [p for p in folder.iterdir() if p.name.startswith(_PROBE_PREFIX)]
    except OSError:
        return
    for p in probes:
        try:
            p.rmdir()  # only ever empty: a non-empty one is not ours and stays
        except OSError:
            pass


def _remove_dirs(created: list[Path]) -> None:
    for d in reversed(created):
        try:
            d.rmdir()
        except OSError:
            pass


def write_json(path: Path, data: dict[str, Any]) -> None:
    """Write ``data`` as indented JSON; a NaN or infinite number is an :class:`OutputError`."""
    try:
        text = json.dumps(data, indent=2, allow_nan=False)
    except ValueError:
        raise OutputError(
            f"{path.name}: a result is not a finite number ({_first_non_finite(data)}); "
            "the inputs are outside the model's valid range"
        ) from None
    path.write_text(text + "\n", encoding="utf-8")


def _first_non_finite(data: Any, path: str = "") -> str:
    import math

    if isinstance(data, dict):
        for k, v in data.items():
            found = _first_non_finite(v, f"{path}.{k}" if path else str(k))
            if found:
                return found
    elif isinstance(data, list | tuple):
        for i, v in enumerate(data):
            found = _first_non_finite(v, f"{path}[{i}]")
            if found:
                return found
    elif isinstance(data, float) and not math.isfinite(data):
        return f"{path} = {data!r}"
    return ""
