"""The EMA's losses, thermal network and energy balance against hand results (no FMI)."""

import math

import numpy as np
import pytest

from flapcosim.ema import losses, power, thermal
from flapcosim.ema.model import EmaModel, simulate
from flapcosim.ema.parameters import DEFAULTS, LOSSES_OFF, pack

D = DEFAULTS


def _state(omega=0.0, i_d=0.0, i_q=0.0, t_w=None, t_r=None):
    x = np.zeros(power.NX)
    x[power.OMEGA], x[power.I_D], x[power.I_Q] = omega, i_d, i_q
    x[power.T_W:power.T_H + 1] = D["thermal.ambient"]
    if t_w is not None:
        x[power.T_W] = t_w
    if t_r is not None:
        x[power.T_R] = t_r
    return x


def _rates(x, p, u_d=0.0, u_q=0.0, rod_force=0.0):
    dx = np.zeros(power.NX)
    power.full_derivatives(x, u_d, u_q, np.full(6, -1.0), rod_force, p, dx)
    return dx


# --- iron loss ---

@pytest.mark.parametrize("f_hz, b, hand", [
    # 0.0169*50*1.5^2 + 5e-5*50^2*1.5^2 + 4.6e-4*50^1.5*1.5^1.5 = 1.90125 + 0.28125 + 0.29880...
    (50.0, 1.5, 0.0169 * 50 * 2.25 + 5e-5 * 2500 * 2.25 + 4.6e-4 * 353.5533906 * 1.8371173),
    # 0.0169*400*1 + 5e-5*160000*1 + 4.6e-4*8000*1 = 6.76 + 8.0 + 3.68 = 18.44
    (400.0, 1.0, 18.44),
])
def test_bertotti_density_by_hand(f_hz, b, hand):
    v = losses.bertotti_density(f_hz, b, D["iron.hysteresis_coefficient"], D["iron.hysteresis_exponent"],
                                D["iron.eddy_coefficient"], D["iron.excess_coefficient"])
    assert v == pytest.approx(hand, rel=1e-7)


@pytest.mark.parametrize("f_hz", [50.0, 113.0])  # and Table 1's rated frequency
def test_iron_loss_power_in_the_model_is_the_formula(f_hz):
    """At no load (|psi_dq| = psi_f at the reference temperature: B = iron.flux_density) and
    electrical frequency f, the model's iron-loss power (torque * omega) is mass * Bertotti."""
    par = {"motor.reference_temperature": D["thermal.ambient"]}
    p = pack(par)
    pn, b = D["motor.pole_pairs"], D["iron.flux_density"]
    omega = 2.0 * math.pi * f_hz / pn
    dx = _rates(_state(omega=omega), p)
    hand = D["iron.mass"] * (0.0169 * f_hz * b ** 2 + 5e-5 * f_hz ** 2 * b ** 2 + 4.6e-4 * f_hz ** 1.5 * b ** 1.5)
    assert dx[power.E_FE] == pytest.approx(hand, rel=1e-12)
    # the loss torque slows the rotor by exactly that power / omega (the rest is the same switched off)
    dx0 = _rates(_state(omega=omega), pack({**par, "losses.iron": 0.0}))
    assert (dx0[power.OMEGA] - dx[power.OMEGA]) * D["motor.inertia"] == pytest.approx(hand / omega, rel=1e-9)
    assert dx0[power.E_FE] == 0.0


def test_iron_flux_density_follows_the_stator_flux():
    p = pack({"motor.reference_temperature": D["thermal.ambient"]})
    psi, lq = D["motor.flux_linkage"], D["motor.inductance_q"]
    iq = 40.0
    b = D["iron.flux_density"] * math.hypot(psi, lq * iq) / psi
    omega = 100.0
    f = D["motor.pole_pairs"] * omega / (2 * math.pi)
    hand = D["iron.mass"] * losses.bertotti_density(f, b, 0.0169, 2.0, 5e-5, 4.6e-4)
    assert _rates(_state(omega=omega, i_q=iq), p)[power.E_FE] == pytest.approx(hand, rel=1e-9)


# --- copper and magnet temperature ---

def test_copper_loss_with_the_winding_resistance_at_its_temperature():
    p = pack({})
    t_w = 273.15 + 120.0
    r_hand = 0.187 * (1.0 + 0.00393 * 95.0)  # 25 degC (the reference: [A24]'s runs) -> 120 degC
    i_d, i_q = 3.0, 40.0
    dx = _rates(_state(i_d=i_d, i_q=i_q, t_w=t_w), p)
    assert dx[power.E_CU] == pytest.approx(1.5 * r_hand * (i_d ** 2 + i_q ** 2), rel=1e-12)
    # and the current equation sees that resistance: did/dt = (0 - R i_d + 0) / L_d
    assert dx[power.I_D] == pytest.approx(-r_hand * i_d / D["motor.inductance_d"], rel=1e-12)
    off = _rates(_state(i_d=i_d, i_q=i_q, t_w=t_w), pack({"losses.resistance_temperature": 0.0}))
    assert off[power.E_CU] == pytest.approx(1.5 * 0.187 * (i_d ** 2 + i_q ** 2), rel=1e-12)


def test_magnet_temperature_derates_the_flux_and_the_torque():
    m = EmaModel({"thermal.initial_rise.rotor": 75.0})  # 25 + 75 = 100 degC: 75 K above the reference
    m.initialize()
    m.x[power.I_Q] = 10.0
    from flapcosim.ema import compiled
    compiled.outputs(m.x, m.d, m.packed_parameters, m.y)
    psi = 0.338 * (1.0 - 0.0012 * 75.0)
    assert m.output("motor_torque") == pytest.approx(1.5 * 4 * psi * 10.0, rel=1e-12)
    # the back-EMF term of the q equation uses the same flux
    omega = 50.0
    dx = _rates(_state(omega=omega, t_r=273.15 + 100.0), m.packed_parameters)
    assert dx[power.I_Q] == pytest.approx(-4 * omega * psi / D["motor.inductance_q"], rel=1e-12)


# --- inverter ---

def test_inverter_loss_at_a_constant_current_by_hand():
    """A DC current of 50 A out of leg a, back through b and c (25 A each), duties 0.7 / 0.4 / 0.4."""
    v_ce0, r_ce, v_f, r_f = 0.9, 9.5e-3, 1.0, 7.5e-3
    # leg a, i > 0: upper IGBT 70 %, lower diode 30 %
    a = 0.7 * (0.9 * 50 + 9.5e-3 * 2500) + 0.3 * (1.0 * 50 + 7.5e-3 * 2500)  # = 48.125 + 20.625
    # legs b, c, i < 0: upper diode 40 %, lower IGBT 60 %
    bc = 0.4 * (1.0 * 25 + 7.5e-3 * 625) + 0.6 * (0.9 * 25 + 9.5e-3 * 625)  # = 11.875 + 17.0625
    sw = 10e3 * 22e-3 * 540.0 / 600.0 * (50 + 25 + 25) / 100.0  # = 198 W
    hand = a + 2 * bc + sw
    assert hand == pytest.approx(68.75 + 2 * 28.9375 + 198.0, rel=1e-12)
    got = losses.inverter_loss(50.0, -25.0, -25.0, 0.7, 0.4, 0.4, 540.0, 10e3, v_ce0, r_ce, v_f, r_f,
                               22e-3, 100.0, 600.0)
    assert got == pytest.approx(hand, rel=1e-12)
    # a clamped leg does not switch
    assert losses.leg_switching_loss(50.0, 1.0, 540.0, 10e3, 22e-3, 100.0, 600.0) == 0.0
    # the same current through the model's average inverter: i_alpha = 50 A at theta = 0
    p = pack({})
    x = _state(i_d=50.0)
    pl = power.inverter_power(x, 0.0, 0.0, np.full(6, -1.0), p)
    assert pl == pytest.approx(losses.inverter_loss(50.0, -25.0, -25.0, 0.5, 0.5, 0.5, 540.0, 10e3, v_ce0, r_ce,
                                                    v_f, r_f, 22e-3, 100.0, 600.0), rel=1e-12)


@pytest.mark.parametrize("m, phi", [(0.0, 0.0), (0.8, 0.3), (0.9, 2.5)])
def test_inverter_loss_over_a_sine_is_the_textbook_mean(m, phi):
    """The instantaneous leg law averaged over an electrical period of sinusoidal PWM equals the
    closed-form mean (application-note formula) for any modulation and power factor."""
    i_peak = 60.0
    n = 20000
    th = (np.arange(n) + 0.5) * 2 * math.pi / n
    tot = 0.0
    for k in range(3):
        shift = -2 * math.pi * k / 3
        duty = 0.5 * (1 + m * np.cos(th + shift))
        cur = i_peak * np.cos(th + shift - phi)
        tot += sum(losses.leg_conduction_loss(i, d, 0.9, 9.5e-3, 1.0, 7.5e-3)
                   + losses.leg_switching_loss(i, d, 540.0, 10e3, 22e-3, 100.0, 600.0) for i, d in zip(cur, duty)) / n
    ref = losses.sinusoidal_inverter_loss(i_peak, m * math.cos(phi), 540.0, 10e3, 0.9, 9.5e-3, 1.0, 7.5e-3, 22e-3,
                                          100.0, 600.0)
    assert tot == pytest.approx(ref, rel=1e-6)


def test_switching_and_average_inverter_losses_agree_over_a_cycle():
    rec = ("energy.inverter", "energy.electrical")
    cmd = lambda t: 0.01 * math.sin(2 * math.pi * 2 * t)  # noqa: E731
    _, avg = simulate(command=cmd, stop=0.5, rod_force=5000.0, record=rec)
    _, sw = simulate(command=cmd, stop=0.5, rod_force=5000.0, record=rec, inverter_model=1)
    assert sw["energy.inverter"][-1] == pytest.approx(avg["energy.inverter"][-1], rel=0.03)
    assert sw["energy.electrical"][-1] == pytest.approx(avg["energy.electrical"][-1], rel=0.03)


# --- thermal network ---

def test_thermal_steady_state_by_hand():
    p = pack({})
    ta = D["thermal.ambient"]
    r_ws, r_sh, r_rs, r_rh, r_ha = 0.02, 0.01, 0.15, 0.3, 0.08
    pw = 300.0  # copper loss only: all of it crosses housing -> ambient
    th = ta + pw * r_ha
    ts = th + pw * r_sh * (r_rs + r_rh) / (r_sh + r_rs + r_rh)  # stator -> housing, directly or via the rotor
    tw = ts + pw * r_ws
    tr = ts - (ts - th) * r_rs / (r_rs + r_rh)
    np.testing.assert_allclose(thermal.steady_state(p, [pw, 0, 0, 0]), [tw, ts, tr, th], rtol=1e-13)
    # and the kernel's right-hand side is at rest there, its heat to ambient the loss
    out = np.zeros(4)
    q = thermal.network_derivatives(tw, ts, tr, th, pw, 0.0, 0.0, 0.0, p, out, 0)
    np.testing.assert_allclose(out, 0.0, atol=1e-12)
    assert q == pytest.approx(pw, rel=1e-12)


def test_thermal_time_constant_of_a_lumped_network_by_hand():
    """Tiny internal resistances: one body of capacity sum C on R_ha, tau = R_ha sum C; a step
    of loss reaches 1 - 1/e of its rise P R_ha at t = tau."""
    par = {f"thermal.resistance.{n}": 1e-9 for n in ("winding_stator", "stator_housing", "rotor_stator",
                                                      "rotor_housing")}
    p = pack(par)
    c_sum = 1200.0 + 4500.0 + 3500.0 + 7000.0
    tau = 0.08 * c_sum
    assert thermal.time_constants(p)[0] == pytest.approx(tau, rel=1e-6)
    ta = D["thermal.ambient"]
    t = thermal.solve(p, [ta] * 4, [200.0, 0, 0, 0], tau)
    assert t[3] - ta == pytest.approx(200.0 * 0.08 * (1 - math.exp(-1)), rel=1e-5)


def test_the_kernels_thermal_integration_is_the_exact_solution():
    """The network as the kernel integrates it (RK4 of network_derivatives, 0.5 s steps) against the
    modal solution, for constant losses in every node."""
    p = pack({})
    q = (150.0, 40.0, 60.0, 5.0)
    t = np.array([D["thermal.ambient"] + 10.0, D["thermal.ambient"], D["thermal.ambient"] + 3.0,
                  D["thermal.ambient"]])
    t0 = t.copy()

    def f(v):
        out = np.zeros(4)
        thermal.network_derivatives(v[0], v[1], v[2], v[3], *q, p, out, 0)
        return out

    h, n = 0.5, 2400  # 20 min
    for _ in range(n):
        k1 = f(t)
        k2 = f(t + 0.5 * h * k1)
        k3 = f(t + 0.5 * h * k2)
        k4 = f(t + h * k3)
        t = t + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    np.testing.assert_allclose(t, thermal.solve(p, t0, q, h * n), rtol=0, atol=1e-6)
    assert thermal.time_constants(p)[-1] < 60.0 < thermal.time_constants(p)[0]


# --- energy balance of a run ---

def _balance(out):
    e = {k: v[-1] for k, v in out.items()}
    lhs = e["energy.electrical"]
    rhs = (e["energy.mechanical"] + e["energy.copper"] + e["energy.iron"] + e["energy.inverter"]
           + e["energy.friction"] + e["energy.damping"] + (e["energy.stored"] - out["energy.stored"][0]))
    heat = e["energy.copper"] + e["energy.iron"] + e["energy.inverter"] + e["energy.friction"] + e["energy.damping"]
    thermal_side = (e["energy.thermal"] - out["energy.thermal"][0]) + e["energy.ambient"]
    return lhs, rhs, heat, thermal_side


ENERGY = ("energy.electrical", "energy.mechanical", "energy.copper", "energy.iron", "energy.inverter",
          "energy.friction", "energy.damping", "energy.stored", "energy.thermal", "energy.ambient")


@pytest.mark.parametrize("inverter_model, par", [
    (0, {}),
    (1, {}),
    (0, {"prsm.clearance": 0.0, "thermal.initial_rise.winding": 40.0, "thermal.initial_rise.rotor": 20.0}),
])
def test_energy_balance_over_a_run(inverter_model, par):
    """electrical in = work on the load + every loss + change of magnetic, kinetic and spring energy,
    to 1e-6 of the input; the losses = change of the stored heat + heat to ambient."""
    cmd = lambda t: 0.01 * math.sin(2 * math.pi * 2 * t)  # noqa: E731
    load = lambda t: 3000.0 + 2000.0 * math.sin(2 * math.pi * 2 * t)  # noqa: E731
    m = EmaModel(par, inverter_model)
    m.initialize()
    out = {k: [m.output(k)] for k in ENERGY}
    dt = 1e-4
    for i in range(5000):
        t = i * dt
        assert m.step(t, dt, cmd(t), m.output("nut_position"), load(t))
        for k in ENERGY:
            out[k].append(m.output(k))
    lhs, rhs, heat, thermal_side = _balance(out)
    assert lhs > 100.0
    assert abs(lhs - rhs) <= 1e-6 * abs(lhs)
    assert abs(heat - thermal_side) <= 1e-9 * heat
    # and the step-mean powers are the energies' increments
    assert m.output("power.electrical") == pytest.approx((out["energy.electrical"][-1] - out["energy.electrical"][-2])
                                                          / dt, rel=1e-9)


def test_switches_off_make_temperatures_irrelevant():
    """With every temperature dependence and loss off, a hot start changes nothing in the motion."""
    cmd = lambda t: 0.01 * math.sin(2 * math.pi * 2 * t)  # noqa: E731
    _, cold = simulate(LOSSES_OFF, command=cmd, stop=0.3, rod_force=1000.0, record=("nut_position", "i_q"))
    hot = {**LOSSES_OFF, "thermal.initial_rise.winding": 80.0, "thermal.initial_rise.rotor": 60.0}
    _, warm = simulate(hot, command=cmd, stop=0.3, rod_force=1000.0, record=("nut_position", "i_q", "loss.inverter",
                                                                             "loss.iron"))
    assert np.array_equal(cold["nut_position"], warm["nut_position"])
    assert np.all(warm["loss.inverter"] == 0.0) and np.all(warm["loss.iron"] == 0.0)
    # switched on, the hot motor needs more current for the same motion (less flux)
    _, hot_on = simulate({"thermal.initial_rise.rotor": 60.0}, command=cmd, stop=0.3, rod_force=1000.0,
                         record=("i_q",))
    _, cold_on = simulate({}, command=cmd, stop=0.3, rod_force=1000.0, record=("i_q",))
    assert np.abs(hot_on["i_q"]).mean() > np.abs(cold_on["i_q"]).mean()


def test_a_switch_must_be_0_or_1():
    with pytest.raises(ValueError, match="losses.iron"):
        pack({"losses.iron": 0.5})
