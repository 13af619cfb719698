"""Step control: adaptive communication steps with rollback, and fixed-point iteration of a macro step.

Used when a scenario sets `step_control = "adaptive"` or `iterations > 1`
(the default fixed, explicit stepping is the runner's plain loop).

Error estimate: the coupling defect.  Over a macro step [t_n, t_{n+1}] every
connected input a slave integrates (not a sampled one) held a value u that the
master chose before the step, from the past (hold: y_n; extrapolation 1: the
midpoint extrapolated from y_{n-1}, y_n).  After the step the source's values
at both ends are known, and the mean of the realised source over the step is
(y_n + y_{n+1}) / 2 to second order.  The defect d = u - (y_n + y_{n+1}) / 2 is
what the slave's input was off on average: about h y'/2 with hold, h² y''/2
with extrapolation (5/12 h² y'' is the true error of the extrapolated
midpoint), and the slave's state error over the step is h times that times its
sensitivity.  The step is accepted when

    err = max_i |d_i| / (absolute_tolerance + tolerance * peak_i) <= 1,

peak_i being the largest |y_i| of the source so far, and at least its nominal
value (the FMI attribute, 1 when the FMU declares none): a relative error "of
the amplitude", which does not collapse where a signal crosses zero or before
it has left zero.  With
fixed-point iteration the defect is taken between the first, explicit pass's
inputs and the last pass's realised values: the error of the predictor, an
upper bound for the converged step's.  The first step of an extrapolating run
has no past and holds, a first-order defect: it is repeated once with the
midpoint values of its first pass (a predictor-corrector start), and its
defect is taken against that second pass's inputs.

A rejected step restores every slave (fmi2SetFMUstate) and the master's own
exchange history, and retries with a smaller step.  The next step is
h * min(2, max(0.2, 0.9 err^(-1/p))), p = 1 (hold) or 2 (extrapolation), with
no growth right after a rejection, within [min_step, max_step].  Steps shorten
to land on every output point (start + k output_interval, and stop) and on
every breakpoint of the master's signals.

Fixed-point iteration: after the first pass, the slaves are restored and the
step repeated (Coupling.iterate) with the last pass's values, until the
connected outputs change by at most absolute_tolerance + coupling_tolerance *
peak between two passes, or `iterations` passes.  Not converged: an adaptive
step is rejected and halved; a fixed step is kept and counted.  With
`coupling_acceleration` the values a repeated pass starts from are chosen by
Aitken relaxation or IQN-ILS (acceleration.py) instead of the last pass's.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import acceleration
from .algorithm import Coupling
from .errors import SimulationError
from .signals import breakpoints

SAFETY, GROW, SHRINK = 0.9, 2.0, 0.2
STRETCH = 1.05  # a step may grow by this much to land on a point instead of leaving a sliver


@dataclass
class StepStatistics:
    accepted: int = 0
    rejected: int = 0
    passes: int = 0  # pass 1 and the repeats of fixed-point iteration, over accepted and rejected steps
    unconverged: int = 0  # fixed steps kept after `iterations` passes without converging
    smallest: float = float("inf")
    largest: float = 0.0
    span: float = 0.0

    def accept(self, h: float):
        self.accepted += 1
        self.smallest = min(self.smallest, h)
        self.largest = max(self.largest, h)
        self.span += h

    def as_dict(self) -> dict:
        n = self.accepted
        return {"accepted_steps": n, "rejected_steps": self.rejected, "iterations": self.passes,
                "unconverged_steps": self.unconverged,
                "smallest_step": self.smallest if n else None, "largest_step": self.largest if n else None,
                "mean_step": self.span / n if n else None}


def fixed_statistics(steps: int, h: float) -> dict:
    """The statistics of the plain fixed-step loop."""
    s = StepStatistics(accepted=steps, passes=steps, smallest=h, largest=h, span=steps * h)
    return s.as_dict()


def landing_points(system, exp) -> tuple[np.ndarray, np.ndarray]:
    """Times an adaptive step lands on, and which of them are output points (recorded).

    No output_interval: every accepted step is recorded, and only stop is an output point here.
    """
    t0, t1 = exp.start, exp.stop
    tol = 1e-9 * (t1 - t0)
    out = []
    if exp.output_interval is not None:  # integer counting, as the fixed loop's times
        n = int(np.floor((t1 - t0) / exp.output_interval + 1e-9))
        out = [t0 + k * exp.output_interval for k in range(1, n + 1) if t0 + k * exp.output_interval < t1 - tol]
    out.append(t1)
    corners = sorted({b for mi in system.master_inputs for b in breakpoints(mi.spec) if t0 + tol < b < t1 - tol})
    points = dict.fromkeys(out, True)
    for b in corners:
        if not any(abs(b - p) <= tol for p in out):
            points[b] = False
    times = np.array(sorted(points))
    return times, np.array([points[t] for t in times])


class Checkpoint:
    """Every slave's FMU state and the coupling's exchange history at one communication point."""

    def __init__(self, coupling: Coupling):
        self.coupling = coupling
        self.states: dict = {}
        self.master = None

    def save(self):
        for name, slave in self.coupling.system.slaves.items():
            old = self.states.get(name)
            self.states[name] = slave.get_state()
            if old is not None:
                slave.free_state(old)
        self.master = self.coupling.snapshot()

    def restore_slaves(self):
        for name, slave in self.coupling.system.slaves.items():
            slave.set_state(self.states[name])

    def restore(self):
        self.restore_slaves()
        self.coupling.restore(self.master)

    def free(self):
        for name, state in self.states.items():
            self.coupling.system.slaves[name].free_state(state)
        self.states.clear()


class Stepper:
    """Drives a coupling from start to stop with adaptive steps and/or fixed-point iteration."""

    def __init__(self, coupling: Coupling, exp, reject_every: int = 0):
        self.c = coupling
        self.exp = exp
        self.adaptive = exp.adaptive
        self.h_min, self.h_max = exp.step_bounds
        self.order = 2 if exp.extrapolation else 1
        self.reject_every = reject_every  # test aid: reject every k-th accepted step once (exactness of rollback)
        self.stats = StepStatistics()
        self.t = exp.start
        c = coupling
        self.peak = np.maximum(np.abs(c.Y), c.y_nominal)
        self.conn_y = np.unique(np.concatenate([link.conn_src for link in c.links.values()]).astype(int))
        if self.adaptive:
            c.U_held = np.zeros_like(c.U)
        self.acc = acceleration.make(exp.coupling_acceleration)

    # -- one attempt of a macro step ------------------------------------------------
    def _scale(self) -> np.ndarray:
        return self.exp.absolute_tolerance + self.exp.iteration_tolerance * self.peak[self.conn_y]

    def _converged(self, before: np.ndarray) -> bool:
        return bool(np.all(np.abs(self.c.Y[self.conn_y] - before) <= self._scale()))

    def _attempt(self, cp: Checkpoint, t: float, h: float, t_next: float) -> bool:
        """All passes of the step; False if fixed-point iteration did not converge."""
        c = self.c
        # an extrapolating adaptive run's first step has no past and holds: one corrector pass starts it
        startup = self.adaptive and c.extrapolation and not c.have_prev
        c.step(t, h, t_next)
        self.stats.passes += 1
        converged = True
        passes = self.exp.iterations
        if self.acc is not None:
            self.acc.start()
        for k in range(1, max(passes, 2 if startup else 1)):
            before = c.Y[self.conn_y].copy()
            cp.restore_slaves()
            c.iterate(t, h, t_next, keep_held=startup and k == 1)
            self.stats.passes += 1
            if passes > 1:
                if self.acc is None:
                    np.maximum(self.peak, np.abs(c.Y), out=self.peak)
                converged = self._converged(before)
                if converged:
                    break
                if self.acc is not None and k + 1 < passes:  # the next pass starts from the accelerated values
                    c.Y[self.conn_y] = self.acc.next(before, c.Y[self.conn_y], self._scale())
        if self.acc is not None:
            # the scale stays that of the step's start while it iterates: a wild pass before the
            # accelerator has its secant must not loosen the test that ends the iteration
            np.maximum(self.peak, np.abs(c.Y), out=self.peak)
        return converged

    def _defect(self) -> tuple[float, int]:
        """err of the last step (module docstring) and the slot of U where it is largest."""
        c = self.c
        if not c.watch_u.size:
            return 0.0, -1
        y = c.watch_y
        d = np.abs(c.U_held[c.watch_u] - 0.5 * (c.Y_prev[y] + c.Y[y]))
        peak = np.maximum(self.peak[y], np.abs(c.Y[y]))
        ratio = d / (self.exp.absolute_tolerance + self.exp.tolerance * peak)
        k = int(np.argmax(ratio))
        return float(ratio[k]), int(c.watch_u[k])

    def _factor(self, err: float) -> float:
        if err <= 0.0:
            return GROW
        return min(GROW, max(SHRINK, SAFETY * err ** (-1.0 / self.order)))

    # -- the run ------------------------------------------------------------------------
    def run(self, emit) -> None:
        """Step from start to stop; emit(t) at every output point (and after every accepted step of an
        adaptive run without output_interval)."""
        if self.adaptive:
            self._run_adaptive(emit)
        else:
            self._run_fixed(emit)

    def _run_fixed(self, emit):
        exp, c = self.exp, self.c
        cp = Checkpoint(c)
        every = exp.output_every
        try:
            for n in range(exp.n_steps):
                t, t_next = exp.start + n * exp.step, exp.start + (n + 1) * exp.step
                cp.save()
                if not self._attempt(cp, t, exp.step, t_next):
                    self.stats.unconverged += 1
                self.stats.accept(exp.step)
                self.t = t_next
                if (n + 1) % every == 0 or n + 1 == exp.n_steps:
                    emit(t_next)
        finally:
            cp.free()

    def _run_adaptive(self, emit):
        exp, c = self.exp, self.c
        points, is_output = landing_points(c.system, exp)
        record_all = exp.output_interval is None
        cp = Checkpoint(c)
        h = min(exp.step, self.h_max)
        grow = True  # False right after a rejection
        i = 0  # next landing point
        forced_done = False
        try:
            t = exp.start
            while i < len(points):
                land = points[i]
                rem = land - t
                H = min(h, self.h_max)
                if rem <= STRETCH * H:
                    H, t_next, landing = rem, land, True
                else:
                    if rem < 2 * H:
                        H = 0.5 * rem
                    t_next, landing = t + H, False
                cp.save()
                converged = self._attempt(cp, t, H, t_next)
                err, worst = self._defect() if converged else (np.inf, -1)
                if err > 1.0:
                    self.stats.rejected += 1
                    if H <= self.h_min * (1 + 1e-9):
                        raise SimulationError(self._failure(t, H, err, worst, converged), t)
                    cp.restore()
                    h = max(self.h_min, H * (0.5 if not converged else min(1.0, self._factor(err))))
                    grow = False
                    continue
                if (self.reject_every and not forced_done
                        and (self.stats.accepted + 1) % self.reject_every == 0):
                    # test aid: throw the accepted step away once, after a longer one, and take it again
                    self.stats.rejected += 1
                    cp.restore()
                    H2 = min(2 * H, exp.stop - t)
                    self._attempt(cp, t, H2, t + H2)
                    cp.restore()
                    forced_done = True
                    continue
                forced_done = False
                np.maximum(self.peak, np.abs(c.Y), out=self.peak)
                self.stats.accept(H)
                fac = self._factor(err) if grow else min(1.0, self._factor(err))
                # a step shortened to land keeps the longer proposal unless its error lowers it
                h = max(h * min(1.0, fac), H * fac) if H < h else H * fac
                h = max(self.h_min, min(self.h_max, h))
                grow = True
                t = t_next
                self.t = t
                out = landing and bool(is_output[i])
                if landing:
                    i += 1
                if out or record_all:
                    emit(t)
        finally:
            cp.free()

    def _failure(self, t, h, err, worst, converged) -> str:
        if not converged:
            return (f"fixed-point iteration did not converge in {self.exp.iterations} passes at t={t:.9g} s "
                    f"with the minimum step {h:.3g} s (experiment.min_step)")
        name = self.c.u_names[worst]
        src = next((f"{cn.src}.{cn.src_var.name}" for cn in self.c.system.connections
                    if f"{cn.dst}.{cn.dst_var.name}" == name), "?")
        return (f"step size control: the coupling error is {err:.3g} times the tolerance at t={t:.9g} s "
                f"with the minimum step {h:.3g} s (experiment.min_step); worst interface variable "
                f"'{name}' (from '{src}')")
