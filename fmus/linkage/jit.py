"""numba's njit, or nothing at all when the package's kernels come compiled ahead of time.

Inside an FMU the package ships `_aot`, its entry points (compiled.py) compiled when the FMU was
built (flapcosim.fmutools.fmubuild).  Then numba is not imported: that saves every FMU instance's
process about half a second of numba's import and first dispatch, and the entry points' calls skip
numba's type dispatch.  The decorated functions stay plain Python there, and the model never calls
them.  Anywhere else (the source tree, an FMU built without `_aot`) numba compiles them as usual.
This file is the same in fmus/ema and fmus/linkage: each package is shipped on its own.
"""

try:
    from . import _aot as AOT
except ImportError:
    AOT = None

if AOT is None:
    import importlib.util
    import os

    from numba import njit

    if importlib.util.find_spec(f"{__package__}.numba_cache") is None:
        # the source tree (an FMU's __init__ installs its numba_cache, fmubuild): numba checks a cached
        # kernel against its own module's file only, and kept the old code of a callee in another module
        # after an edit of that one.  The package's kernels are cached under a hash of all its sources
        try:
            from flapcosim.fmutools.fmu_numba_cache import install
        except ImportError:  # the package without flapcosim: numba's own cache
            pass
        else:
            _here = os.path.dirname(os.path.realpath(__file__))
            install(__package__, _here, os.path.join(_here, "__pycache__"))
else:
    def njit(*args, **kwargs):
        if len(args) == 1 and callable(args[0]) and not kwargs:
            return args[0]
        return lambda func: func
