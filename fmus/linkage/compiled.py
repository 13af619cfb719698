"""The compiled functions the model calls: compiled ahead of time (`_aot`, in an FMU) or by numba.

AHEAD_OF_TIME gives each its numba signature for fmubuild's ahead-of-time build: the types the
model passes (C-contiguous float64 and int64 arrays, floats).  Both builds give the same numbers,
bit for bit (tests/interop/test_ahead_of_time.py).
"""

from . import dynamics, integrator
from .jit import AOT

_F1, _F2, _I1 = "f8[::1]", "f8[:, ::1]", "i8[::1]"
_SYSTEM = f"{_F1}, {_F2}, {_F1}, {_F2}"  # G, cb, om, sl

AHEAD_OF_TIME = {
    "advance_or_keep": (integrator.advance_or_keep,
                        f"Tuple((f8, b1))(f8, f8, {_F1}, f8, {_I1}, {_F1}, {_I1}, {_F2}, f8, f8, {_SYSTEM},"
                        f" {_F1}, f8, f8, {_I1}, {_F1})"),
    "output_vector": (dynamics.output_vector, f"void({_F1}, f8, f8, {_SYSTEM}, {_I1}, {_F1}, {_F1}, {_F1})"),
    "evaluate": (dynamics.evaluate, f"{_F1}({_F1}, f8, f8, {_SYSTEM}, {_I1}, {_F1}, {_F1})"),
    "wear_outputs": (dynamics.wear_outputs, f"void({_F1}, {_F1})"),
}

if AOT is None:
    advance_or_keep, output_vector, evaluate = integrator.advance_or_keep, dynamics.output_vector, dynamics.evaluate
    wear_outputs = dynamics.wear_outputs
else:
    advance_or_keep, output_vector, evaluate = AOT.advance_or_keep, AOT.output_vector, AOT.evaluate
    wear_outputs = AOT.wear_outputs
