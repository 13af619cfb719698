"""The integrators of Model Exchange slaves: CVODE (SUNDIALS, as fmpy ships it) and explicit Euler.

Both work on a `Model`, the four calls an integrator makes of an ME instance: set the time and the
continuous states, get the derivatives and the event indicators (straight into the solver's own
arrays).  `advance(t, t_stop)` integrates from t towards t_stop (CVODE: up to t_stop; Euler: one
of its steps) and stops earlier at the first zero crossing of an event indicator; it leaves the
instance at the time it returns, with the states of that time set.  After an event the slave calls `reinit(t)`: the states (and the right-
hand side) may have jumped, so the solver restarts from what the instance now holds.
"""

from __future__ import annotations

import ctypes
import math
from dataclasses import dataclass
from typing import Callable

import numpy as np


@dataclass
class Model:
    nx: int
    nz: int
    set_time: Callable[[float], None]
    set_x: Callable[[int, int], None]  # (pointer to nx doubles, nx)
    get_x: Callable[[int, int], None]
    get_dx: Callable[[int, int], None]
    get_z: Callable[[int, int], None]


def crossing(before: np.ndarray, after: np.ndarray) -> bool:
    """An event indicator crossed zero: from > 0 to <= 0, or from < 0 to >= 0 (leaving 0 is none)."""
    return bool(np.any(((before > 0) & (after <= 0)) | ((before < 0) & (after >= 0))))


class IntegratorError(Exception):
    """The solver failed; the slave names the instance and the time."""


class Euler:
    """Explicit Euler with a fixed step (max_step; the communication step if none), the last step of an
    interval shortened to land on t_stop.  A state event is the end of the step in which an event
    indicator changed sign (as fmpy's ForwardEuler): located to one step, not by root finding."""

    name = "euler"

    def __init__(self, model: Model, t0: float, relative_tolerance: float, max_step: float | None):
        self.m = model
        self.h = max_step
        self.x = np.zeros(max(model.nx, 1))
        self.dx = np.zeros_like(self.x)
        self.z = np.zeros(max(model.nz, 1))
        self.z_new = np.zeros_like(self.z)
        self._px, self._pdx = self.x.ctypes.data, self.dx.ctypes.data
        self._pz, self._pz_new = self.z.ctypes.data, self.z_new.ctypes.data
        self.steps = self.rhs = self.root_returns = 0
        self.reinit(t0)

    def reinit(self, t: float):
        if self.m.nx:
            self.m.get_x(self._px, self.m.nx)
        if self.m.nz:
            self.m.get_z(self._pz, self.m.nz)

    def advance(self, t: float, t_stop: float, h_default: float, limit: float | None = None) -> tuple[float, bool]:
        """One Euler step towards t_stop (the slave calls fmi2CompletedIntegratorStep after each)."""
        m, h = self.m, self.h or h_default
        t_next = t_stop if t + h >= t_stop - 1e-12 * h else t + h
        if m.nx:
            m.get_dx(self._pdx, m.nx)
            self.rhs += 1
            self.x[: m.nx] += (t_next - t) * self.dx[: m.nx]
        m.set_time(t_next)
        if m.nx:
            m.set_x(self._px, m.nx)
        self.steps += 1
        if m.nz:
            m.get_z(self._pz_new, m.nz)
            crossed = crossing(self.z[: m.nz], self.z_new[: m.nz])
            self.z[:] = self.z_new
            if crossed:
                self.root_returns += 1
                return t_next, True
        return t_next, False

    def totals(self) -> tuple[int, int]:
        return self.steps, self.rhs

    def free(self):
        pass


_ptr = ctypes.c_void_p


class Cvode:
    """CVODE (BDF, Newton with a dense linear solver), tolerances relative_tolerance and, per state,
    relative_tolerance x its nominal value; root finding on the event indicators.  `advance` returns at
    t_stop (or a root); CVODE never steps past `limit` (CVodeSetStopTime): a time event, or t_stop."""

    name = "cvode"

    def __init__(self, model: Model, t0: float, relative_tolerance: float, max_step: float | None,
                 get_nominals: Callable[[int, int], None]):
        from fmpy.sundials import (
            CV_BDF, CV_NORMAL, CV_ROOT_RETURN, CVodeCreate, CVodeGetRootInfo, CVodeInit, CVodeReInit,
            CVodeRootInit, CVodeSetLinearSolver, CVodeSetMaxNumSteps, CVodeSetMaxStep, CVodeSetNoInactiveRootWarn,
            CVodeSVtolerances, CVRhsFn, CVRootFn, N_VNew_Serial, NV_DATA_S, SUN_COMM_NULL, SUNContext,
            SUNContext_Create, SUNContext_PushErrHandler, SUNDenseMatrix, SUNErrHandlerFn, SUNLinSol_Dense,
        )
        from fmpy.sundials.libraries import sundials_cvode
        from fmpy.sundials.nvector_serial import _N_VectorContent_Serial

        self.m = model
        self._CVode = sundials_cvode.CVode
        self._CVode.argtypes = [ctypes.c_void_p, ctypes.c_double, ctypes.c_void_p, ctypes.c_void_p, ctypes.c_int]
        self._CVode.restype = ctypes.c_int
        self._set_stop = sundials_cvode.CVodeSetStopTime
        self._set_stop.argtypes, self._set_stop.restype = [ctypes.c_void_p, ctypes.c_double], ctypes.c_int
        self._clear_stop = sundials_cvode.CVodeClearStopTime
        self._clear_stop.argtypes, self._clear_stop.restype = [ctypes.c_void_p], ctypes.c_int
        self._get_long = {}
        for name in ("CVodeGetNumSteps", "CVodeGetNumRhsEvals", "CVodeGetNumGEvals"):
            fn = getattr(sundials_cvode, name)
            fn.argtypes, fn.restype = [ctypes.c_void_p, ctypes.POINTER(ctypes.c_long)], ctypes.c_int
            self._get_long[name] = fn
        self._NORMAL, self._ROOT_RETURN = CV_NORMAL, CV_ROOT_RETURN
        self._root_info, self._reinit_fn = CVodeGetRootInfo, CVodeReInit
        self._data_offset = _N_VectorContent_Serial.data.offset
        self.rtol = relative_tolerance
        self.nx = max(model.nx, 1)  # CVODE needs a state: a model without one gets a dummy x' = 0
        self.error = None
        self.steps = self.rhs = self.root_returns = 0  # counters of the solver's past lives (reinit resets them)

        self.ctx = SUNContext()
        self._check(SUNContext_Create(SUN_COMM_NULL, ctypes.byref(self.ctx)), "SUNContext_Create")
        self.x = N_VNew_Serial(self.nx, self.ctx)
        self.abstol = N_VNew_Serial(self.nx, self.ctx)
        self.px = ctypes.cast(NV_DATA_S(self.x), ctypes.c_void_p).value
        self.np_x = np.ctypeslib.as_array(NV_DATA_S(self.x), (self.nx,))
        self.np_atol = np.ctypeslib.as_array(NV_DATA_S(self.abstol), (self.nx,))
        self.np_x[:] = 0.0
        self.np_atol[:] = 1.0
        if model.nx:
            model.get_x(self.px, model.nx)
            get_nominals(ctypes.cast(NV_DATA_S(self.abstol), ctypes.c_void_p).value, model.nx)
            np.abs(self.np_atol, out=self.np_atol)
        self.np_atol *= relative_tolerance
        self.mem = CVodeCreate(CV_BDF, self.ctx)
        # the callbacks take their N_Vectors and gout as plain addresses (fmpy's prototypes, cast): the
        # data pointer is then two reads of memory, where fmpy's NV_DATA_S costs two ctypes casts a call
        self._cb_f = ctypes.CFUNCTYPE(ctypes.c_int, ctypes.c_double, ctypes.c_void_p, ctypes.c_void_p,
                                      ctypes.c_void_p)(self._rhs)
        self._cb_g = ctypes.CFUNCTYPE(ctypes.c_int, ctypes.c_double, ctypes.c_void_p, ctypes.c_void_p,
                                      ctypes.c_void_p)(self._roots)
        self._f = ctypes.cast(self._cb_f, CVRhsFn)  # kept, with the callbacks: CVODE holds the pointers
        self._g = ctypes.cast(self._cb_g, CVRootFn)
        self._eh = SUNErrHandlerFn(self._on_error)
        self._check(CVodeInit(self.mem, self._f, t0, self.x), "CVodeInit")
        self._check(CVodeSVtolerances(self.mem, relative_tolerance, self.abstol), "CVodeSVtolerances")
        self._check(CVodeRootInit(self.mem, model.nz, self._g), "CVodeRootInit")
        self.A = SUNDenseMatrix(self.nx, self.nx, self.ctx)
        self.LS = SUNLinSol_Dense(self.x, self.A, self.ctx)
        self._check(CVodeSetLinearSolver(self.mem, self.LS, self.A), "CVodeSetLinearSolver")
        if max_step is not None:
            self._check(CVodeSetMaxStep(self.mem, max_step), "CVodeSetMaxStep")
        self._check(CVodeSetMaxNumSteps(self.mem, 100000), "CVodeSetMaxNumSteps")
        self._check(CVodeSetNoInactiveRootWarn(self.mem), "CVodeSetNoInactiveRootWarn")
        self._check(SUNContext_PushErrHandler(self.ctx, self._eh, None), "SUNContext_PushErrHandler")
        self._tret = ctypes.c_double(0.0)
        self._ptret = ctypes.addressof(self._tret)
        self._roots_found = np.zeros(max(model.nz, 1), np.int32)

    def _check(self, flag: int, what: str):
        if flag < 0:
            raise IntegratorError(f"{what} failed (CVODE flag {flag})")

    def _on_error(self, line, func, file, msg, err_code, err_user_data, ctx):
        self.error = (msg or b"").decode(errors="replace").strip()

    def _data(self, v: int) -> int:
        """The data pointer of a serial N_Vector at address v: v->content->data (content: its first field)."""
        return _ptr.from_address(_ptr.from_address(v).value + self._data_offset).value

    def _rhs(self, t, y, ydot, user_data):
        m = self.m
        try:
            m.set_time(t)
            if m.nx:
                m.set_x(self._data(y), m.nx)
                m.get_dx(self._data(ydot), m.nx)
            else:
                ctypes.c_double.from_address(self._data(ydot)).value = 0.0
        except Exception as e:  # an FMU call failed: CVODE stops with an unrecoverable RHS failure
            self.error = str(e)
            return -1
        return 0

    def _roots(self, t, y, gout, user_data):
        m = self.m
        try:
            m.set_time(t)
            if m.nx:
                m.set_x(self._data(y), m.nx)
            m.get_z(gout, m.nz)
        except Exception as e:
            self.error = str(e)
            return -1
        return 0

    def counters(self) -> tuple[int, int]:
        """(steps, right-hand side evaluations) of this life of the solver."""
        out = []
        for name in ("CVodeGetNumSteps", "CVodeGetNumRhsEvals"):
            v = ctypes.c_long(0)
            self._get_long[name](self.mem, ctypes.byref(v))
            out.append(v.value)
        return out[0], out[1]

    def reinit(self, t: float):
        steps, rhs = self.counters()
        self.steps += steps
        self.rhs += rhs
        if self.m.nx:
            self.m.get_x(self.px, self.m.nx)
        self._check(self._reinit_fn(self.mem, t, self.x), "CVodeReInit")

    def totals(self) -> tuple[int, int]:
        steps, rhs = self.counters()
        return self.steps + steps, self.rhs + rhs

    def advance(self, t: float, t_stop: float, h_default: float, limit: float | None = None) -> tuple[float, bool]:
        """To t_stop; CVODE never steps past `limit` (a time event, or t_stop itself when None: the
        slave passes a later limit where nothing changes at t_stop, and CVODE's own steps may then
        span communication points, the states at t_stop interpolated)."""
        self.error = None
        if limit is None or limit <= t_stop:
            self._check(self._set_stop(self.mem, t_stop), "CVodeSetStopTime")
        elif math.isinf(limit):
            self._clear_stop(self.mem)
        else:
            self._check(self._set_stop(self.mem, limit), "CVodeSetStopTime")
        flag = self._CVode(self.mem, t_stop, self.x, self._ptret, self._NORMAL)
        if flag < 0:
            raise IntegratorError(f"CVODE failed (flag {flag}): {self.error or 'no message'}")
        t_ret = t_stop if flag != self._ROOT_RETURN and abs(self._tret.value - t_stop) <= 1e-14 * max(1.0, abs(t_stop)) \
            else self._tret.value
        m = self.m
        m.set_time(t_ret)
        if m.nx:
            m.set_x(self.px, m.nx)
        if flag == self._ROOT_RETURN:
            self.root_returns += 1
            return t_ret, True
        return t_ret, False

    def free(self):
        from fmpy.sundials import CVodeFree

        if self.mem is not None:
            CVodeFree(ctypes.byref(ctypes.c_void_p(self.mem)))
            self.mem = None
