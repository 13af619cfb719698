"""A numba cache for a physics package shipped inside an FMU, wherever the FMU is extracted.

numba caches a compiled function in the __pycache__ next to its source.  flapcosim extracts an
FMU once per content hash, but other masters (Ecos, libcosim, the FMU Compliance Checker) unzip it
into a new folder for every run, and the package's kernels were then compiled again each time:
20-40 s before the first step.  `fmubuild` copies this file into every project FMU's package as
`numba_cache.py` and has the package's `__init__` call `install`, which puts a locator first in
numba's list: the functions of that package (and only those) are cached in
<cache>/numba/<package>-<hash of its sources>/, where <cache> is $FLAPCOSIM_CACHE or
~/.cache/flapcosim, as for the master.  numba checks each entry against the source's content
hash and its own version.  Where that folder cannot be written, numba's own locators apply.

The locator list is a numba internal (`CacheImpl._locator_classes`, `_CacheImpl` before numba
0.61); without it the FMU simply compiles as before.
"""

import hashlib
import os


def _cache_root() -> str:
    base = os.environ.get("FLAPCOSIM_CACHE") or os.path.join(
        os.environ.get("XDG_CACHE_HOME") or os.path.expanduser("~/.cache"), "flapcosim")
    return os.path.join(base, "numba")


def install(package: str, package_dir: str, root: str | None = None) -> None:
    """Cache the numba functions defined in the modules of `package_dir` in <root>/<package>-<hash of
    all its sources>/ (root: <cache>/numba by default): an edit of any module of the package, not only
    of the function's own, gives a new folder (numba would keep a changed callee inlined)."""
    try:
        from numba.core import caching
        from numba.core.caching import _CacheLocator, _SourceFileBackedLocatorMixin
    except ImportError:
        return
    impl = getattr(caching, "CacheImpl", None) or getattr(caching, "_CacheImpl", None)  # renamed in 0.61
    if impl is None:
        return
    package_dir = os.path.realpath(package_dir)
    digest = hashlib.sha256()
    for name in sorted(os.listdir(package_dir)):
        if name.endswith(".py"):
            with open(os.path.join(package_dir, name), "rb") as f:
                digest.update(name.encode() + b"\0" + f.read())
    cache_path = os.path.join(root or _cache_root(), f"{package}-{digest.hexdigest()[:16]}")

    class PackageCacheLocator(_SourceFileBackedLocatorMixin, _CacheLocator):
        def __init__(self, py_func, py_file):
            self._py_file = py_file
            self._lineno = py_func.__code__.co_firstlineno

        def get_cache_path(self):
            return cache_path

        @classmethod
        def from_function(cls, py_func, py_file):
            if os.path.dirname(os.path.realpath(py_file)) != package_dir:
                return None
            return super().from_function(py_func, py_file)  # None when the folder is not writable

    try:
        impl._locator_classes.insert(0, PackageCacheLocator)
    except AttributeError:
        pass
