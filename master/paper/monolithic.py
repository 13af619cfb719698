"""The monolithic reference: the EMA and the linkage integrated together in one process, no FMI.

The same equations as the two FMUs (`flapcosim.ema.power.full_derivatives`, losses and thermal
network included, `flapcosim.linkage.dynamics.evaluate`) and the same discrete controller
(`flapcosim.ema.kernel.controller_sample`, sampled at the current-loop rate), but the coupling
is exact: the linkage's drive sees the nut velocity of the same instant (x_d = its integral),
the nut sees the drive force of the same instant, and the controller samples the rod position
at its own sample instants.  Between two controller samples the joint state [EMA x, linkage y]
is integrated by one adaptive Dormand-Prince 5(4) with the linkage integrator's contact-onset
location (`flapcosim.linkage.integrator`), at a tight tolerance.  Average-value inverter only.

    t, rec = simulate("scenarios/paper/s54_ema_j1.toml")   # rec: name -> array on the sample grid
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ..cosim import interrupt
from ..cosim.errors import Interrupted
from ..ema import kernel as EK
from ..ema.dynamics import V_N, X_N
from ..ema.parameters import DEFAULTS as EMA_DEFAULTS
from ..ema.parameters import P_FI, pack
from ..ema.power import NX, full_derivatives
from ..linkage.dynamics import AUX_FDRIVE, AUX_SIZE, AUX_THDD, S, evaluate
from ..linkage.integrator import A21, A31, A32, A41, A42, A43, A51, A52, A53, A54, A61, A62, A63, A64, A65
from ..linkage.integrator import B1, B3, B4, B5, B6, error_norm, latch_contacts, next_step, onset_step
from ..linkage.model import LinkageModel

RTOL = 1e-8  # relative tolerance of the joint integration
ATOL_SCALE = 1e-2  # the linkage's absolute tolerances times this
# i_d, i_q, theta, omega, x_n, v_n, x_h, v_h; then the node temperatures and the energies (flapcosim.ema.power)
EMA_ATOL = np.concatenate([[1e-6, 1e-6, 1e-9, 1e-6, 1e-12, 1e-9, 1e-12, 1e-9], np.full(NX - 8, 1e-6)])
AVERAGE_INVERTER = np.full(6, -1.0)  # power.inverter_power's leg data: the average-value inverter's


@njit(cache=True)
def _rhs(z, ud, uq, u_load, p, G, cb, om, sl, flags, vd0, aux):
    x = z[:NX]
    dy = evaluate(z[NX:], x[V_N], u_load, G, cb, om, sl, flags, vd0, aux)
    dx = np.empty(NX)
    full_derivatives(x, ud, uq, AVERAGE_INVERTER, aux[AUX_FDRIVE], p, dx)
    dz = np.empty(z.shape[0])
    dz[:NX] = dx
    dz[NX:] = dy
    return dz


@njit(cache=True)
def _advance(t, t_end, z, h, flags, vd0, ud, uq, u_load, p, G, cb, om, sl, atol, rtol, hmax, aux):
    """integrator.advance on the joint state z = [x_ema, y_linkage]; onset location on the joints.

    The Dormand-Prince loop is integrator.advance's (without its Rosenbrock mode) with _rhs for
    evaluate.  One loop cannot serve both: a jitted function that takes the right-hand side as an
    argument misses numba's cache in every new process (numba 0.68 keys it on the function object),
    and the FMU's start-up needs that cache; the linkage FMU must also stay self-contained.  So the
    step control (error_norm, onset_step, latch_contacts, next_step) is what is shared.
    """
    N = z.shape[0]
    aux_new = np.zeros(AUX_SIZE)
    k1 = _rhs(z, ud, uq, u_load, p, G, cb, om, sl, flags, vd0, aux)
    retries = 0
    hmin = 1e-14 * max(1.0, abs(t_end))
    yt = np.empty(N)
    znew = np.empty(N)
    while t < t_end:
        hs = min(h, hmax)
        last = False
        if hs >= t_end - t:
            hs = t_end - t
            last = True
        clipped = hs < min(h, hmax)
        h_prop = h
        h = hs
        for i in range(N):
            yt[i] = z[i] + h * A21 * k1[i]
        k2 = _rhs(yt, ud, uq, u_load, p, G, cb, om, sl, flags, vd0, aux_new)
        for i in range(N):
            yt[i] = z[i] + h * (A31 * k1[i] + A32 * k2[i])
        k3 = _rhs(yt, ud, uq, u_load, p, G, cb, om, sl, flags, vd0, aux_new)
        for i in range(N):
            yt[i] = z[i] + h * (A41 * k1[i] + A42 * k2[i] + A43 * k3[i])
        k4 = _rhs(yt, ud, uq, u_load, p, G, cb, om, sl, flags, vd0, aux_new)
        for i in range(N):
            yt[i] = z[i] + h * (A51 * k1[i] + A52 * k2[i] + A53 * k3[i] + A54 * k4[i])
        k5 = _rhs(yt, ud, uq, u_load, p, G, cb, om, sl, flags, vd0, aux_new)
        for i in range(N):
            yt[i] = z[i] + h * (A61 * k1[i] + A62 * k2[i] + A63 * k3[i] + A64 * k4[i] + A65 * k5[i])
        k6 = _rhs(yt, ud, uq, u_load, p, G, cb, om, sl, flags, vd0, aux_new)
        for i in range(N):
            znew[i] = z[i] + h * (B1 * k1[i] + B3 * k3[i] + B4 * k4[i] + B5 * k5[i] + B6 * k6[i])
        k7 = _rhs(znew, ud, uq, u_load, p, G, cb, om, sl, flags, vd0, aux_new)
        err = error_norm(h, k1, k3, k4, k5, k6, k7, z, znew, atol, rtol)
        if err > 1.0:
            h = h * max(0.2, 0.9 * err ** -0.2)
            if h < hmin:
                return t, h, False
            continue
        hon = onset_step(h, G, flags, aux, aux_new)  # a contact onset inside the step: land on it
        if hon < h and retries < 30:
            retries += 1
            h = hon
            continue
        retries = 0
        t = t_end if last else t + h
        for i in range(N):
            z[i] = znew[i]
        changed, _ = latch_contacts(G, flags, vd0, aux_new)
        for i in range(AUX_SIZE):
            aux[i] = aux_new[i]
        k1 = _rhs(z, ud, uq, u_load, p, G, cb, om, sl, flags, vd0, aux) if changed else k7
        h = next_step(h, h_prop, err, clipped)
    return t, h, True


def _signal_value(spec: dict, t: float) -> float:
    from ..cosim.signals import make_signal

    return float(make_signal(spec)(t))


def simulate(path, overrides=(), stop_time=None, rtol=RTOL, record_every=1):
    """Run a scenarios/paper EMA case monolithically; returns (t, {name: array}) on the controller's
    sample grid (every `record_every` samples).  Master inputs: ema.position_command and
    linkage.load_torque as in the scenario."""
    from ..cosim.scenario_files import load

    sc = load(path, overrides, stop_time)
    if set(sc.fmus) != {"ema", "linkage"}:
        raise ValueError(f"{path}: the monolithic reference needs the coupled system (ema + linkage)")
    ema_par = dict(EMA_DEFAULTS)
    ema_par.update(sc.fmus["ema"]["parameters"])
    p = pack(ema_par)
    lm = LinkageModel(sc.fmus["linkage"]["parameters"])
    x, d, k = EK.initial_state(p, sc.experiment.start)
    y = lm.y.copy()
    z = np.concatenate([x, y])
    atol = np.concatenate([EMA_ATOL, lm.atol * ATOL_SCALE])
    cmd = sc.inputs["ema.position_command"]
    load_spec = sc.inputs.get("linkage.load_torque", {"signal": "constant", "value": 0.0})
    ts = 1.0 / p[P_FI]
    n = int(round((sc.experiment.stop - sc.experiment.start) / ts))
    flags, vd0, aux = lm.flags.copy(), lm.vd0.copy(), np.zeros(AUX_SIZE)
    names = ("ema.nut_position", "linkage.rod_position", "linkage.rod_force", "linkage.shaft_angle",
             "linkage.shaft_speed", "linkage.shaft_acceleration")
    rec = {nm: [] for nm in names}
    times = []
    nq, th0 = lm.n, lm.geom.theta0

    def record(t):
        u_load = _signal_value(load_spec, t)
        _rhs(z, d[EK.D_UD], d[EK.D_UQ], u_load, p, lm.G, lm.cb, lm.om, lm.sl, flags, vd0, aux)
        yy = z[NX:]
        times.append(t)
        rec["ema.nut_position"].append(z[X_N])
        rec["linkage.rod_position"].append(yy[S])
        rec["linkage.rod_force"].append(aux[AUX_FDRIVE])
        rec["linkage.shaft_angle"].append(yy[nq - 1] - th0)
        rec["linkage.shaft_speed"].append(yy[2 * nq - 1])
        rec["linkage.shaft_acceleration"].append(aux[AUX_THDD])

    t, h = sc.experiment.start, 1e-6
    record(t)
    for i in range(n):
        t_i = sc.experiment.start + i * ts
        if interrupt.received() is not None:  # SIGINT/SIGTERM under stop_on_signals: stop at a sample
            raise Interrupted(f"monolithic reference interrupted at t = {t_i:g} s", interrupt.received())
        EK.controller_sample(z[:NX], d, k, _signal_value(cmd, t_i), z[NX + S], p, 0)
        t_next = sc.experiment.start + (i + 1) * ts
        u_load = _signal_value(load_spec, t_i)
        t, h, ok = _advance(t_i, t_next, z, h, flags, vd0, d[EK.D_UD], d[EK.D_UQ], u_load, p, lm.G, lm.cb,
                            lm.om, lm.sl, atol, rtol, lm.hmax, aux)
        if not ok or not np.all(np.isfinite(z)):
            raise FloatingPointError(f"monolithic reference failed at t = {t_i:g} s")
        if (i + 1) % record_every == 0:
            record(t_next)
    return np.array(times), {nm: np.array(v) for nm, v in rec.items()}
