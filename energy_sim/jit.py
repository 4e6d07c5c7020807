"""numba's ``njit``, imported once for every compiled module of the package.

numba reads an optional ``.numba_config.yaml`` from the *current working
directory* if PyYAML is installed; a stray file there could change how the
kernels compile, and the import would pull PyYAML into the physics layers.
Hiding PyYAML during the import switches that feature off (``NUMBA_*``
environment variables still work).

numba's on-disk cache (``cache=True``) is invalidated when the source file of
the cached function changes, but not when a function or constant it uses from
*another* file does (numba's documented caching limitation): after an edit of
``drive/step.py``, the period kernel of ``period/kernel.py`` that inlines its
per-sample step would load its stale machine code and give the old numbers.
So the source stamp of each of the package's compiled functions is numba's own
(its file) together with one hash of all the files compiled code can reach — the
layers from ``period`` down (the import-linter contract keeps compiled code from
importing anything higher; a test keeps compiled code inside them): an edit of
any of them recompiles every kernel, an edit elsewhere (cells, reports, the CLI)
none. ``NUMBA_CACHE_LOCATOR_CLASSES`` replaces numba's locators, and this with
them (:data:`PACKAGE_STAMP` is then False).
"""

from __future__ import annotations

import hashlib
import os
import sys
from pathlib import Path

#: the package folder
_ROOT = Path(__file__).resolve().parent
#: what compiled code can reach: the layers from ``period`` down (pyproject's layers)
COMPILED_LAYERS = (
    "period",
    "dynamics",
    "drive",
    "motion",
    "optimize.py",
    "paths.py",
    "jit.py",
    "cache.py",
    "checks.py",
    "exceptions.py",
)


def _layer_files(root: Path) -> list[Path]:
    """The ``.py`` files of :data:`COMPILED_LAYERS` below ``root``, in a fixed order; a
    missing layer is an error (a renamed one would silently drop out of the stamp)."""
    files = []
    for name in COMPILED_LAYERS:
        path = root / name
        if not path.exists():
            raise FileNotFoundError(f"compiled layer {name!r} not found below {root}")
        if not path.is_dir():
            files.append(path)
            continue
        for folder, subfolders, names in os.walk(path):
            # numba's cache files are most of a layer's entries: not walked
            subfolders[:] = sorted(d for d in subfolders if d != "__pycache__")
            files += [Path(folder, n) for n in sorted(names) if n.endswith(".py")]
    return files


def sources_stamp(root: Path = _ROOT) -> str:
    """A hash of the contents of every ``.py`` file of :data:`COMPILED_LAYERS` below
    ``root``: the part of each compiled function's source stamp that its imports share."""
    digest = hashlib.sha256()
    for f in _layer_files(root):
        digest.update(f.relative_to(root).as_posix().encode() + b"\0")
        digest.update(f.read_bytes() + b"\0")
    return digest.hexdigest()


_STAMP: dict[tuple, str] = {}  # sources_stamp() by the files' (path, mtime, size)


def _current_stamp() -> str:
    """:func:`sources_stamp` of the package, hashed again only when a file's modification
    time or size changed (an edit in a running interpreter, then a reload, is seen)."""
    files = _layer_files(_ROOT)
    key = tuple((str(f), st.st_mtime_ns, st.st_size) for f in files for st in (f.stat(),))
    if key not in _STAMP:
        _STAMP.clear()
        _STAMP[key] = sources_stamp()
    return _STAMP[key]


def _import_numba():
    if "numba" in sys.modules or "yaml" in sys.modules:
        import numba

        return numba
    sys.modules["yaml"] = None  # type: ignore[assignment]  # `import yaml` raises ImportError
    try:
        import numba
    finally:
        del sys.modules["yaml"]
    return numba


def _install_package_stamp(numba) -> bool:
    """Put locators first in numba's list whose source stamp, for files of this package,
    adds :func:`sources_stamp` to numba's own (other files: numba's locators alone).
    False where numba's caching internals differ from those this was written against,
    or where NUMBA_CACHE_LOCATOR_CLASSES overrides them (numba then works as it is)."""
    try:
        from numba.core import caching
    except ImportError:  # pragma: no cover - numba without its caching module
        return False
    impl = getattr(caching, "CacheImpl", None) or getattr(caching, "_CacheImpl", None)
    # public names since numba 0.6x, underscored before
    bases = [
        getattr(caching, n, None) or getattr(caching, f"_{n}", None)
        for n in ("UserProvidedCacheLocator", "InTreeCacheLocator", "UserWideCacheLocator")
    ]
    if impl is None or not isinstance(getattr(impl, "_locator_classes", None), list):
        return False
    if getattr(numba.config, "CACHE_LOCATOR_CLASSES", None):
        return False  # NUMBA_CACHE_LOCATOR_CLASSES set: numba uses those locators alone
    if any(b is None or not hasattr(b, "get_source_stamp") for b in bases):
        return False
    if any(getattr(c, "_energy_sim_stamp", False) for c in impl._locator_classes):
        return True  # already installed (a reload of this module)

    def package_locator(base):
        class PackageLocator(base):
            _energy_sim_stamp = True

            def get_source_stamp(self):
                # the function's own file (numba's stamp) and what its imports share
                return (super().get_source_stamp(), _current_stamp())

            @classmethod
            def from_function(cls, py_func, py_file):
                try:
                    Path(py_file).resolve().relative_to(_ROOT)
                except (ValueError, OSError):
                    return None  # not this package's: numba's own locators
                return super().from_function(py_func, py_file)

        PackageLocator.__name__ = PackageLocator.__qualname__ = f"Package{base.__name__}"
        return PackageLocator

    impl._locator_classes[:0] = [package_locator(b) for b in bases]
    return True


#: ``numba.njit``. Compiled functions cache their machine code next to the module
#: (``cache=True``); ``inline="always"`` marks the per-sample stage functions that
#: every loop inlines (one home, the speed of a hand-fused loop).
_numba = _import_numba()
#: whether the package-wide source stamp is in use (True on the numba versions tested)
PACKAGE_STAMP = _install_package_stamp(_numba)
njit = _numba.njit


def compiled_for(dispatcher, *args):
    """The machine code of ``dispatcher`` for exactly the numba types of ``args``.

    Compiled, or loaded from the cache, once; the returned callable skips the
    dispatcher's typing of the arguments at every call — a few µs when records
    (structrefs, NamedTuples of arrays) are passed, more than a small kernel's
    work. Every later call must pass arguments of these same types (dtype,
    dimensions, layout, writeability): the caller guarantees it.
    """
    from numba import typeof

    return dispatcher.compile(tuple(typeof(a) for a in args))
