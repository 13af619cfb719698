"""EMA physics against hand results (no FMI)."""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from flapcosim.ema import dynamics, kernel, pmsm
from flapcosim.ema.control import pi_step
from flapcosim.ema.inverter import leg_average, legs_to_alpha_beta, svpwm_duties
from flapcosim.ema.model import EmaModel, simulate
from flapcosim.ema.parameters import DEFAULTS, pack
from flapcosim.ema.roller_screw import contact_force, friction_force

NO_FRICTION = {"prsm.friction.coulomb": 0.0, "prsm.friction.stribeck": 0.0,
               "prsm.friction.load_coefficient": 0.0, "prsm.friction.quadrant_coefficient": 0.0}


def test_torque_and_back_emf_constants_match_table_1():
    pn, psi = DEFAULTS["motor.pole_pairs"], DEFAULTS["motor.flux_linkage"]
    assert pmsm.torque_constant_per_rms_amp(pn, psi) == pytest.approx(2.87, rel=5e-3)  # N.m/A
    assert pmsm.back_emf_constant_line_rms_per_krpm(pn, psi) == pytest.approx(174.0, rel=5e-3)  # V/krpm
    # the dq torque with id = 0: Te = 1.5 pn psi_f iq, per peak ampere
    te = pmsm.electromagnetic_torque(0.0, 10.0, 4.07e-3, 4.07e-3, pn, psi)
    assert te == pytest.approx(1.5 * pn * psi * 10.0, rel=1e-14)


def test_steady_speed_under_constant_voltage():
    """Open-loop motor at u_q = 100 V, u_d = 0, no load: the speed settles where Te = B omega."""
    par = {**NO_FRICTION, "prsm.clearance": 0.0}
    p = pack(par)
    v = {**DEFAULTS, **par}
    r, L, pn, psi, b = (v["motor.resistance"], v["motor.inductance_q"], v["motor.pole_pairs"],
                        v["motor.flux_linkage"], v["motor.viscous_friction"])
    uq = 100.0

    def residual(w):  # hand steady state: i_q from the torque balance, i_d from the d equation
        iq = b * w / (1.5 * pn * psi)
        i_d = pn * w * L * iq / r
        return r * iq + pn * w * L * i_d + pn * w * psi - uq

    w_hand = brentq(residual, 1.0, 200.0, xtol=1e-12)
    sol = solve_ivp(dynamics.f, (0.0, 1.5), np.zeros(dynamics.NX), args=((0.0, uq, 0.0), p),
                    method="LSODA", rtol=1e-10, atol=1e-12)
    x = sol.y[:, -1]
    assert x[dynamics.OMEGA] == pytest.approx(w_hand, rel=1e-6)
    assert x[dynamics.I_Q] == pytest.approx(b * w_hand / (1.5 * pn * psi), rel=1e-4)
    # the nut follows the screw: v_n = omega p / (2 pi)
    assert x[dynamics.V_N] == pytest.approx(w_hand * v["prsm.lead"] / (2 * math.pi), rel=1e-6)


def test_backlash_dead_band_of_the_contact_law():
    k, c, gap = 1e8, 1e4, 1e-4
    for delta in (-0.5e-4, -1e-5, 0.0, 2e-5, 0.5e-4):
        assert contact_force(delta, 0.3, k, c, gap) == 0.0
    assert contact_force(0.8e-4, 0.0, k, c, gap) == pytest.approx(k * 0.3e-4, rel=1e-12)
    assert contact_force(-0.8e-4, 0.0, k, c, gap) == pytest.approx(-k * 0.3e-4, rel=1e-12)
    # a separating contact never pulls
    assert contact_force(0.51e-4, -10.0, k, c, gap) == 0.0
    # no play: linear spring-damper through zero
    assert contact_force(-1e-6, 2e-3, k, c, 0.0) == pytest.approx(-100.0 + 20.0, rel=1e-12)


def test_backlash_lost_motion_in_the_running_ema():
    """Free nut, no rod force: the screw travels across the whole play at each reversal."""
    gap = 0.5e-3
    m = EmaModel({"prsm.clearance": gap})
    m.initialize(0.0)
    dt, deltas = 1e-4, []
    for n in range(20000):
        t = n * dt
        assert m.step(t, dt, 0.01 * math.sin(2 * math.pi * 1.0 * t), m.output("nut_position"), 0.0)
        if t > 0.5:
            deltas.append(dynamics.prsm_deflection(m.x, m.packed_parameters)[0])
    span = max(deltas) - min(deltas)
    # the play plus the flank penetration at each impact, v_rel * sqrt(m / k) ~ a few um
    assert gap < span < gap + 10e-6


@pytest.mark.parametrize("w, fe, quadrant", [(50.0, 4000.0, +1), (-50.0, -4000.0, +1),
                                             (50.0, -4000.0, -1), (-50.0, 4000.0, -1)])
def test_friction_law_in_every_quadrant(w, fe, quadrant):
    fc, fs, w1r, b, c, eps = 500.0, 250.0, 2.0, 0.25, 0.05, 0.1
    f = friction_force(w, fe, fc, fs, w1r, b, c, eps)
    hand = (fc + fs * math.exp(-abs(w) / w1r) + abs(fe) * (b + c * quadrant)) * math.copysign(1.0, w)
    assert f == pytest.approx(hand, rel=1e-12)
    # driving against the load (w Fe > 0) costs more than being aided by it
    assert abs(f) == pytest.approx(500.0 + 4000.0 * (0.30 if quadrant > 0 else 0.20), rel=1e-9)


def test_friction_stribeck_and_regularised_sign():
    fc, fs, w1r, eps = 500.0, 250.0, 2.0, 0.1
    assert friction_force(w1r, 0.0, fc, fs, w1r, 0.25, 0.0, eps) == pytest.approx(
        (fc + fs / math.e) * math.tanh(w1r / eps), rel=1e-12)
    assert friction_force(0.0, 3000.0, fc, fs, w1r, 0.25, 0.05, eps) == 0.0
    ws = np.linspace(-5, 5, 101)
    fes = np.linspace(-1e4, 1e4, 21)
    # it always dissipates
    assert all(friction_force(w, fe, fc, fs, w1r, 0.25, 0.05, eps) * w >= 0.0 for w in ws for fe in fes)


def test_transmission_ratio():
    """Slow ramp: nut travel per rotor angle is p / (2 pi) (8 mm per revolution)."""
    m = EmaModel({"prsm.clearance": 0.0})
    m.initialize(0.0)
    dt, samples = 1e-4, {}
    for n in range(6000):
        t = n * dt
        m.step(t, dt, min(t, 0.5) * 0.02, m.output("nut_position"), 0.0)
        if n + 1 in (3000, 5000):
            samples[n + 1] = (m.output("nut_position"), m.output("motor_angle"))
    (x1, th1), (x2, th2) = samples[3000], samples[5000]
    assert x2 - x1 > 3e-3
    assert (x2 - x1) / (th2 - th1) == pytest.approx(8e-3 / (2 * math.pi), rel=1e-4)


def test_limits_are_hit_when_the_command_asks_for_more():
    p = DEFAULTS
    # +100 mm, reversed to -100 mm while running at the speed limit: the current limit on the reversal
    # (with the speed integral of the sheet, 0.2 A/rad: the paper cases run without it, docs/calibration.md)
    m = EmaModel({"control.speed.ki": 0.2})
    m.initialize(0.0)
    rec = {k: [] for k in ("i_q", "motor_speed", "u_d", "u_q", "iq_ref")}
    for n in range(4000):
        t = n * 1e-4
        m.step(t, 1e-4, 0.1 if t < 0.15 else -0.1, m.output("nut_position"), 0.0)
        for k in rec:
            rec[k].append(m.d[kernel.D_IQ_REF] if k == "iq_ref" else m.output(k))
    rec = {k: np.array(v) for k, v in rec.items()}
    iq, w = rec["i_q"], rec["motor_speed"]
    assert rec["iq_ref"].min() == -p["motor.current_limit"]
    assert np.abs(rec["iq_ref"]).max() == p["motor.current_limit"]
    # the current follows to within the voltage the bus leaves at full speed, and never beyond the limit
    assert iq.min() < -0.9 * p["motor.current_limit"]
    assert np.abs(iq).max() < 1.03 * p["motor.current_limit"]
    # the speed reference sits at the limit; the speed P loop lags it by the friction and viscous
    # torque over Kv*Kt (about 2 %) until the slow integral (Ki = 0.2 A/rad) catches up
    assert w.max() == pytest.approx(p["motor.speed_limit"], rel=0.03)
    assert w.min() == pytest.approx(-p["motor.speed_limit"], rel=0.03)
    assert np.abs(w).max() < p["motor.speed_limit"]
    assert np.hypot(rec["u_d"], rec["u_q"]).max() <= p["inverter.dc_voltage"] / math.sqrt(3) * (1 + 1e-12)
    # a low DC bus caps the speed through the back-EMF
    vdc = 250.0
    t, out = simulate({"inverter.dc_voltage": vdc}, command=lambda t: 0.05, stop=0.4, step=1e-4,
                      record=("motor_speed", "u_d", "u_q"))
    u = np.hypot(out["u_d"], out["u_q"])
    assert u.max() == pytest.approx(vdc / math.sqrt(3), rel=1e-12)
    # id = 0 no-load speed at the voltage limit; a saturated d-axis PI lets id go slightly negative
    # (incidental field weakening), hence the 15 % margin; the speed limit (188 rad/s) is never reached
    w_bus = vdc / math.sqrt(3) / (p["motor.pole_pairs"] * p["motor.flux_linkage"])
    assert 0.9 * w_bus < out["motor_speed"].max() < 1.15 * w_bus


def test_pi_anti_windup_recovers_at_once():
    integ, ts = 0.0, 1e-3
    for _ in range(1000):  # long saturation
        u, integ = pi_step(10.0, integ, 1.0, 5.0, ts, 2.0)
        assert u == 2.0
    assert integ == 0.0  # conditional integration: no wind-up while the error pushes into the limit
    u, integ = pi_step(-1.0, integ, 1.0, 5.0, ts, 2.0)
    assert u < 2.0  # the output leaves the limit as soon as the error reverses


def test_svpwm_leg_means():
    period = 1e-4
    assert leg_average(0.0, period, 0.3, period) == pytest.approx(0.3, rel=1e-12)
    assert leg_average(0.25 * period, 0.75 * period, 0.5, period) == pytest.approx(0.0, abs=1e-12)
    assert leg_average(0.2 * period, 0.8 * period, 0.5, period) == pytest.approx(0.1 / 0.6, rel=1e-12)
    # 0.1 T high at the end of the first period, 2 x 0.3 T, then 0.15 T: 0.85 T out of 2.5 T
    assert leg_average(0.9 * period, 3.4 * period, 0.3, period) == pytest.approx(0.34, rel=1e-12)
    assert leg_average(0.0, 0.1 * period, 0.5, period) == pytest.approx(1.0, rel=1e-12)
    # duties from a reference reproduce it on average (linear range)
    ua, ub = 200.0, -120.0
    da, db, dc = svpwm_duties(ua, ub, 540.0)
    assert legs_to_alpha_beta(da, db, dc, 540.0) == pytest.approx((ua, ub), rel=1e-12)


def _amplitude(t, x, f):
    sel = t >= t[-1] - 2.0 / f - 1e-12
    return 0.5 * (x[sel].max() - x[sel].min())


def test_switching_inverter_tracks_the_average_model():
    cmd = lambda t: 0.01 * math.sin(2 * math.pi * 2.0 * t)  # noqa: E731
    t, avg = simulate(command=cmd, stop=1.5, step=1e-4, record=("nut_position", "i_q"))
    t, sw = simulate(command=cmd, stop=1.5, step=1e-4, inverter_model=1, record=("nut_position", "i_q"))
    assert _amplitude(t, sw["nut_position"], 2.0) == pytest.approx(_amplitude(t, avg["nut_position"], 2.0), rel=5e-3)
    # sampled once per carrier period the ripple is invisible (synchronous sampling); within a
    # period the switching model shows it
    ripple = {}
    for model in (0, 1):
        t, o = simulate(command=lambda t: 0.01, stop=0.05, step=1e-5, inverter_model=model, record=("i_q",))
        ripple[model] = np.abs(np.diff(o["i_q"][t > 0.04])).max()
    assert ripple[1] > 10 * ripple[0]


@pytest.mark.parametrize("f", [2.0, 4.0])
def test_communication_step_up_to_1ms(f):
    """The internal substeps make the result nearly independent of the caller's step."""
    cmd = lambda t: 0.01 * math.sin(2 * math.pi * f * t)  # noqa: E731
    amps = []
    for h in (1e-5, 1e-3):
        t, out = simulate(command=cmd, stop=1.5, step=h)
        amps.append(_amplitude(t, out["nut_position"], f))
    assert amps[1] == pytest.approx(amps[0], rel=5e-3)
