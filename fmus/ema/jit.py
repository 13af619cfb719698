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
    from numba import njit
else:
    def njit(*args, **kwargs):
        if len(args) == 1 and callable(args[0]) and not kwargs:
            return args[0]
        return lambda func: func
