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
So the package's compiled functions carry one source stamp for all the files
compiled code can reach — the layers from ``period`` down (the import-linter
contract keeps compiled code from importing anything higher): an edit of any of
them recompiles every kernel, an edit elsewhere (cells, reports, the CLI) none.
"""

from __future__ import annotations

import hashlib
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


def sources_stamp(root: Path = _ROOT) -> str:
    """A hash of the contents of every ``.py`` file of :data:`COMPILED_LAYERS` below
    ``root``: the source stamp of each compiled function of the package."""
    digest = hashlib.sha256()
    for name in COMPILED_LAYERS:
        path = root / name
        files = sorted(path.rglob("*.py")) if path.is_dir() else [path]
        for f in files:
            if f.is_file():
                digest.update(f.relative_to(root).as_posix().encode() + b"\0")
                digest.update(f.read_bytes() + b"\0")
    return digest.hexdigest()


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


_STAMP: list[str] = []  # sources_stamp() of this process, computed on first use


def _install_package_stamp(numba) -> bool:
    """Put locators first in numba's list whose source stamp, for files of this package,
    is :func:`sources_stamp` (else they are numba's own). False where numba's caching
    internals differ from those this was written against (numba then works as it is)."""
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
    if any(b is None or not hasattr(b, "get_source_stamp") for b in bases):
        return False
    if any(getattr(c, "_energy_sim_stamp", False) for c in impl._locator_classes):
        return True  # already installed (a reload of this module)

    def package_locator(base):
        class PackageLocator(base):
            _energy_sim_stamp = True

            def get_source_stamp(self):
                if not _STAMP:
                    _STAMP.append(sources_stamp())
                return _STAMP[0]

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
