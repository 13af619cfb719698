"""The compiled functions the model calls: compiled ahead of time (`_aot`, in an FMU) or by numba.

AHEAD_OF_TIME gives each its numba signature for fmubuild's ahead-of-time build: the types the
model passes (C-contiguous float64 and int64 arrays, floats, the inverter model as an integer).
Both builds give the same numbers, bit for bit (tests/interop/test_ahead_of_time.py).
"""

from . import kernel
from .jit import AOT

_F1, _I1 = "f8[::1]", "i8[::1]"

AHEAD_OF_TIME = {
    "advance": (kernel.advance, f"i8({_F1}, {_F1}, {_I1}, f8, f8, f8, f8, f8, {_F1}, i8, {_F1})"),
    "outputs": (kernel.outputs, f"void({_F1}, {_F1}, {_F1}, {_F1})"),
}

if AOT is None:
    advance, outputs = kernel.advance, kernel.outputs
else:
    advance, outputs = AOT.advance, AOT.outputs
