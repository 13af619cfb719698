"""EMA parameters: one table of defaults with units and source tags.

Values follow the parameter sheet (shared/reference/flap-parameters.md, §6, §9, §10).
Tags: SRC = stated in [A24], DER = derived from SRC numbers, ASSUMED = no source.
Every name is an FMI parameter of the EMA FMU; `PARAM_INDEX` gives its slot in the
float64 array the compiled kernel reads (the order of `PARAMETERS`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


# the linkage's table (fmus/linkage/parameters.py) has the same shape: each physics package is zipped
# into its FMU on its own and imported as a plain package by the master, so they do not share the class
@dataclass(frozen=True)
class Parameter:
    name: str
    value: float
    unit: str
    tag: str  # SRC | DER | ASSUMED
    description: str


_RPM = 2.0 * math.pi / 60.0

PARAMETERS: tuple[Parameter, ...] = (
    # --- PMSM (Table 1, sheet §6.1) ---
    Parameter("motor.resistance", 0.187, "Ohm", "SRC",
              "stator resistance per phase (dq R) at motor.reference_temperature"),
    Parameter("motor.inductance_d", 4.07e-3, "H", "SRC", "d-axis inductance (Ld = Lq assumed, surface PM)"),
    Parameter("motor.inductance_q", 4.07e-3, "H", "SRC", "q-axis inductance"),
    Parameter("motor.pole_pairs", 4.0, "1", "DER", "pole pairs pn ('pole number 8' read as 8 poles)"),
    Parameter("motor.flux_linkage", 0.338, "Wb", "DER", "PM flux linkage psi_f (from Kt = 2.87 N.m/A_rms, pn = 4)"),
    Parameter("motor.inertia", 0.015, "kg.m2", "SRC", "rotor inertia incl. the integrated PRSM screw"),
    Parameter("motor.viscous_friction", 0.002 / _RPM, "N.m.s/rad", "DER", "viscous friction (0.002 N.m/rpm)"),
    Parameter("motor.current_limit", 65.7 * math.sqrt(2.0), "A", "ASSUMED",
              "iq reference limit, peak A (stall current 65.7 A rms)"),
    Parameter("motor.speed_limit", 1800.0 * _RPM, "rad/s", "ASSUMED", "speed reference limit (rated 1800 rpm)"),
    # --- inverter (sheet §6.2) ---
    Parameter("inverter.dc_voltage", 540.0, "V", "ASSUMED", "DC-bus voltage; SVPWM linear limit |u_dq| <= Vdc/sqrt(3)"),
    Parameter("inverter.carrier_frequency", 10e3, "Hz", "ASSUMED",
              "PWM carrier frequency (switching model; both models' switching losses)"),
    Parameter("inverter.substeps_per_carrier", 20.0, "1", "ASSUMED",
              "integration substeps per carrier period (switching model only)"),
    # --- controllers (sheet §6.3; gains fitted there to Table 4) ---
    Parameter("control.current.sample_rate", 10e3, "Hz", "ASSUMED", "current-loop sample rate"),
    Parameter("control.current.kp", 12.8, "V/A", "ASSUMED", "current PI proportional gain (500 Hz, L*wc)"),
    Parameter("control.current.ki", 587.0, "V/(A.s)", "ASSUMED", "current PI integral gain (R*wc)"),
    Parameter("control.speed.sample_rate", 5e3, "Hz", "ASSUMED", "speed-loop sample rate (divides the current rate)"),
    Parameter("control.speed.kp", 0.40, "A.s/rad", "ASSUMED",
              "speed PI proportional gain, iq peak A per rad/s (sheet 0.32; calibrated, docs/ema-calibration.md)"),
    Parameter("control.speed.ki", 0.0, "A/rad", "ASSUMED",
              "speed PI integral gain (sheet 0.20; 0 = proportional, calibrated to [A24] Table 5, docs/calibration.md)"),
    Parameter("control.position.sample_rate", 1e3, "Hz", "ASSUMED", "position-loop sample rate (divides the current rate)"),
    Parameter("control.position.kp", 22.0, "1/s", "ASSUMED",
              "position gain: nut-side speed command per metre of error (sheet 20.7; calibrated)"),
    Parameter("control.position.ki", 0.0, "1/s2", "ASSUMED", "position integral gain (0 = P controller)"),
    # --- PRSM (sheet §6.4) ---
    Parameter("prsm.lead", 8e-3, "m", "SRC", "screw lead p: nut travel per screw revolution"),
    Parameter("prsm.contact_stiffness", 1e8, "N/m", "ASSUMED", "axial contact stiffness (validation value A17)"),
    Parameter("prsm.contact_damping", 1e4, "N.s/m", "ASSUMED", "axial contact damping, acts in contact only (A19)"),
    Parameter("prsm.clearance", 0.05e-3, "m", "ASSUMED", "total axial backlash (dead band width), 0 = none (A18)"),
    Parameter("prsm.moving_mass", 8.0, "kg", "ASSUMED", "nut + output rod mass (A20)"),
    Parameter("prsm.friction.coulomb", 500.0, "N", "ASSUMED", "Eq. 19 fc, at the nut (A22)"),
    Parameter("prsm.friction.stribeck", 250.0, "N", "ASSUMED", "Eq. 19 fs, at the nut (A22)"),
    Parameter("prsm.friction.stribeck_speed", 2.0, "rad/s", "ASSUMED", "Eq. 19 w1r, screw speed of the Stribeck decay (A22)"),
    Parameter("prsm.friction.load_coefficient", 0.25, "1", "ASSUMED", "Eq. 19 b, mean load coefficient (A23)"),
    Parameter("prsm.friction.quadrant_coefficient", 0.0, "1", "ASSUMED", "Eq. 19 c, quadrant coefficient (A23)"),
    Parameter("prsm.friction.sign_speed", 0.1, "rad/s", "ASSUMED",
              "regularisation of sgn(w): tanh(w/w_eps), avoids stick-slip chatter"),
    # --- anchorage (sheet §6.4) ---
    Parameter("anchorage.stiffness", 1e8, "N/m", "ASSUMED", "housing-to-structure stiffness (validation value A17)"),
    Parameter("anchorage.damping", 1e4, "N.s/m", "ASSUMED", "housing-to-structure damping (A19)"),
    Parameter("anchorage.housing_mass", 30.0, "kg", "ASSUMED",
              "axially moving housing + stator + rotor mass on the anchorage (not in the sheet)"),
    # --- initial condition and numerics ---
    Parameter("initial.position", 0.0, "m", "ASSUMED", "initial nut position (motor angle starts at x0*2*pi/p)"),
    Parameter("solver.max_substep", 25e-6, "s", "ASSUMED", "largest internal RK4 substep"),
    # --- the coupling (numerics of a co-simulation, not of the actuator) ---
    Parameter("coupling.stiffness", 0.0, "N/m", "DER",
              "dF/dx of rod_force by the nut position (the element that makes it, e.g. the linkage's drive "
              "spring): inside a step rod_force follows the nut's motion relative to the rod's (moving on "
              "at its velocity from the last steps' rod_position); 0 = held"),
    Parameter("coupling.damping", 0.0, "N.s/m", "DER",
              "dF/dv of rod_force by the nut velocity (e.g. the drive spring's damping); 0 = held"),
    # --- losses (issue 25; docs/ema.md "Losses"): switches 1 = on, 0 = off ---
    Parameter("losses.iron", 1.0, "1", "ASSUMED", "switch: Bertotti iron loss, a loss torque on the rotor"),
    Parameter("losses.inverter", 1.0, "1", "ASSUMED", "switch: inverter conduction + switching losses (DC-bus draw)"),
    Parameter("losses.resistance_temperature", 1.0, "1", "ASSUMED",
              "switch: the winding resistance follows the winding temperature"),
    Parameter("losses.flux_temperature", 1.0, "1", "ASSUMED", "switch: the magnet flux follows the magnet temperature"),
    Parameter("motor.reference_temperature", 298.15, "K", "ASSUMED",
              "temperature of motor.resistance and motor.flux_linkage: the ambient of [A24]'s runs (it states none)"),
    Parameter("motor.resistance_temperature_coefficient", 0.00393, "1/K", "ASSUMED",
              "alpha_Cu of R(T) = R (1 + alpha (T - T_ref)) (annealed copper, IEC 60028)"),
    Parameter("motor.flux_temperature_coefficient", -0.0012, "1/K", "ASSUMED",
              "reversible flux coefficient of the NdFeB magnets (Br, -0.11..-0.12 %/K in catalogues)"),
    Parameter("iron.mass", 9.0, "kg", "ASSUMED", "stator core mass (teeth + yoke) of a 165 N.m, 31 kW PMSM"),
    Parameter("iron.flux_density", 1.5, "T", "ASSUMED",
              "peak core flux density at the magnet flux motor.flux_linkage (scales with |psi_dq|)"),
    Parameter("iron.hysteresis_coefficient", 0.0169, "W/kg", "ASSUMED",
              "Bertotti k_h, per Hz and T^beta (0.35 mm M270-35A class: P1.5/50 ~ 2.5 W/kg, P1.0/400 ~ 18 W/kg)"),
    Parameter("iron.hysteresis_exponent", 2.0, "1", "ASSUMED", "Bertotti beta"),
    Parameter("iron.eddy_coefficient", 5.0e-5, "W/kg", "ASSUMED", "Bertotti k_e, per Hz^2 and T^2 (as k_h)"),
    Parameter("iron.excess_coefficient", 4.6e-4, "W/kg", "ASSUMED", "Bertotti k_x, per (Hz.T)^1.5 (as k_h)"),
    Parameter("inverter.igbt.threshold_voltage", 0.9, "V", "ASSUMED",
              "IGBT V_CE0 (1200 V / 100 A module class, datasheet output curve at 125 degC)"),
    Parameter("inverter.igbt.resistance", 9.5e-3, "Ohm", "ASSUMED", "IGBT r_CE (as V_CE0)"),
    Parameter("inverter.diode.threshold_voltage", 1.0, "V", "ASSUMED", "freewheeling diode V_F0 (as V_CE0)"),
    Parameter("inverter.diode.resistance", 7.5e-3, "Ohm", "ASSUMED", "freewheeling diode r_F (as V_CE0)"),
    Parameter("inverter.switching_energy", 22e-3, "J", "ASSUMED",
              "E_on + E_off + E_rr per switching period of a leg at the reference current and voltage"),
    Parameter("inverter.switching_reference_current", 100.0, "A", "ASSUMED", "datasheet current of the energies"),
    Parameter("inverter.switching_reference_voltage", 600.0, "V", "ASSUMED", "datasheet voltage of the energies"),
    # --- thermal network (thermal.py): winding, stator iron, rotor (magnets + screw), housing, ambient ---
    Parameter("thermal.ambient", 298.15, "K", "ASSUMED", "ambient temperature (25 degC)"),
    Parameter("thermal.capacity.winding", 1200.0, "J/K", "ASSUMED", "winding heat capacity (~3 kg copper)"),
    Parameter("thermal.capacity.stator", 4500.0, "J/K", "ASSUMED", "stator iron heat capacity (~10 kg steel)"),
    Parameter("thermal.capacity.rotor", 3500.0, "J/K", "ASSUMED", "rotor, magnets and screw (~8 kg steel)"),
    Parameter("thermal.capacity.housing", 7000.0, "J/K", "ASSUMED", "housing (~8 kg aluminium)"),
    Parameter("thermal.resistance.winding_stator", 0.02, "K/W", "ASSUMED", "winding to stator (slot liner, impregnation)"),
    Parameter("thermal.resistance.stator_housing", 0.01, "K/W", "ASSUMED", "stator to housing (shrink fit)"),
    Parameter("thermal.resistance.rotor_stator", 0.15, "K/W", "ASSUMED", "rotor to stator (air gap)"),
    Parameter("thermal.resistance.rotor_housing", 0.3, "K/W", "ASSUMED", "rotor to housing (bearings, nut)"),
    Parameter("thermal.resistance.housing_ambient", 0.08, "K/W", "ASSUMED",
              "housing to ambient (natural convection + mounting)"),
    Parameter("thermal.initial_rise.winding", 0.0, "K", "ASSUMED", "initial winding temperature above ambient"),
    Parameter("thermal.initial_rise.stator", 0.0, "K", "ASSUMED", "initial stator temperature above ambient"),
    Parameter("thermal.initial_rise.rotor", 0.0, "K", "ASSUMED", "initial rotor temperature above ambient"),
    Parameter("thermal.initial_rise.housing", 0.0, "K", "ASSUMED", "initial housing temperature above ambient"),
)

# the parameter sheet's values of the gains recalibrated to [A24] Tables 4 and 5 (docs/ema-calibration.md,
# docs/calibration.md);
# scenarios/ema/sheet_gains.toml runs them
SHEET_VALUES: dict[str, float] = {"control.speed.kp": 0.32, "control.speed.ki": 0.20, "control.position.kp": 20.7}

PARAM_INDEX: dict[str, int] = {p.name: i for i, p in enumerate(PARAMETERS)}
DEFAULTS: dict[str, float] = {p.name: p.value for p in PARAMETERS}
UNITS: dict[str, str] = {p.name: p.unit for p in PARAMETERS}

# slots used by the kernel (module-level ints are compile-time constants for numba)
P_R = PARAM_INDEX["motor.resistance"]
P_LD = PARAM_INDEX["motor.inductance_d"]
P_LQ = PARAM_INDEX["motor.inductance_q"]
P_PN = PARAM_INDEX["motor.pole_pairs"]
P_PSI = PARAM_INDEX["motor.flux_linkage"]
P_J = PARAM_INDEX["motor.inertia"]
P_B = PARAM_INDEX["motor.viscous_friction"]
P_IMAX = PARAM_INDEX["motor.current_limit"]
P_WMAX = PARAM_INDEX["motor.speed_limit"]
P_VDC = PARAM_INDEX["inverter.dc_voltage"]
P_FPWM = PARAM_INDEX["inverter.carrier_frequency"]
P_NPWM = PARAM_INDEX["inverter.substeps_per_carrier"]
P_FI = PARAM_INDEX["control.current.sample_rate"]
P_KPI = PARAM_INDEX["control.current.kp"]
P_KII = PARAM_INDEX["control.current.ki"]
P_FV = PARAM_INDEX["control.speed.sample_rate"]
P_KPV = PARAM_INDEX["control.speed.kp"]
P_KIV = PARAM_INDEX["control.speed.ki"]
P_FX = PARAM_INDEX["control.position.sample_rate"]
P_KPX = PARAM_INDEX["control.position.kp"]
P_KIX = PARAM_INDEX["control.position.ki"]
P_LEAD = PARAM_INDEX["prsm.lead"]
P_KP = PARAM_INDEX["prsm.contact_stiffness"]
P_CP = PARAM_INDEX["prsm.contact_damping"]
P_GAP = PARAM_INDEX["prsm.clearance"]
P_MN = PARAM_INDEX["prsm.moving_mass"]
P_FC = PARAM_INDEX["prsm.friction.coulomb"]
P_FS = PARAM_INDEX["prsm.friction.stribeck"]
P_W1R = PARAM_INDEX["prsm.friction.stribeck_speed"]
P_FB = PARAM_INDEX["prsm.friction.load_coefficient"]
P_FQ = PARAM_INDEX["prsm.friction.quadrant_coefficient"]
P_WEPS = PARAM_INDEX["prsm.friction.sign_speed"]
P_KA = PARAM_INDEX["anchorage.stiffness"]
P_CA = PARAM_INDEX["anchorage.damping"]
P_MH = PARAM_INDEX["anchorage.housing_mass"]
P_X0 = PARAM_INDEX["initial.position"]
P_HMAX = PARAM_INDEX["solver.max_substep"]
P_KC = PARAM_INDEX["coupling.stiffness"]
P_CC = PARAM_INDEX["coupling.damping"]
P_SW_FE = PARAM_INDEX["losses.iron"]
P_SW_INV = PARAM_INDEX["losses.inverter"]
P_SW_RT = PARAM_INDEX["losses.resistance_temperature"]
P_SW_PSIT = PARAM_INDEX["losses.flux_temperature"]
P_TREF = PARAM_INDEX["motor.reference_temperature"]
P_ALPHA = PARAM_INDEX["motor.resistance_temperature_coefficient"]
P_KPSI = PARAM_INDEX["motor.flux_temperature_coefficient"]
P_MFE = PARAM_INDEX["iron.mass"]
P_BFE = PARAM_INDEX["iron.flux_density"]
P_KH = PARAM_INDEX["iron.hysteresis_coefficient"]
P_BETA = PARAM_INDEX["iron.hysteresis_exponent"]
P_KE = PARAM_INDEX["iron.eddy_coefficient"]
P_KX = PARAM_INDEX["iron.excess_coefficient"]
P_VCE0 = PARAM_INDEX["inverter.igbt.threshold_voltage"]
P_RCE = PARAM_INDEX["inverter.igbt.resistance"]
P_VF = PARAM_INDEX["inverter.diode.threshold_voltage"]
P_RF = PARAM_INDEX["inverter.diode.resistance"]
P_ESW = PARAM_INDEX["inverter.switching_energy"]
P_IREF = PARAM_INDEX["inverter.switching_reference_current"]
P_VREF = PARAM_INDEX["inverter.switching_reference_voltage"]
P_TAMB = PARAM_INDEX["thermal.ambient"]
P_CW = PARAM_INDEX["thermal.capacity.winding"]
P_CS = PARAM_INDEX["thermal.capacity.stator"]
P_CR = PARAM_INDEX["thermal.capacity.rotor"]
P_CH = PARAM_INDEX["thermal.capacity.housing"]
P_RWS = PARAM_INDEX["thermal.resistance.winding_stator"]
P_RSH = PARAM_INDEX["thermal.resistance.stator_housing"]
P_RRS = PARAM_INDEX["thermal.resistance.rotor_stator"]
P_RRH = PARAM_INDEX["thermal.resistance.rotor_housing"]
P_RHA = PARAM_INDEX["thermal.resistance.housing_ambient"]
P_DTW0 = PARAM_INDEX["thermal.initial_rise.winding"]
P_DTS0 = PARAM_INDEX["thermal.initial_rise.stator"]
P_DTR0 = PARAM_INDEX["thermal.initial_rise.rotor"]
P_DTH0 = PARAM_INDEX["thermal.initial_rise.housing"]
N_PARAMS = len(PARAMETERS)

SWITCHES = ("losses.iron", "losses.inverter", "losses.resistance_temperature", "losses.flux_temperature")
# every loss and temperature dependence off: the paper's constant-parameter PMSM
LOSSES_OFF: dict[str, float] = {n: 0.0 for n in SWITCHES}

# inverter models (the FMU's Integer parameter `inverter.model`)
INVERTER_AVERAGE = 0
INVERTER_SWITCHING = 1


def _positive(values: dict[str, float], *names: str) -> None:
    for n in names:
        if not values[n] > 0.0:
            raise ValueError(f"parameter '{n}' must be > 0, got {values[n]!r}")


def _divisor(values: dict[str, float], fast: str, slow: str) -> int:
    ratio = values[fast] / values[slow]
    n = round(ratio)
    if n < 1 or abs(ratio - n) > 1e-9 * ratio:
        raise ValueError(f"'{slow}' ({values[slow]} Hz) must divide '{fast}' ({values[fast]} Hz) by a whole number")
    return int(n)


def pack(values: dict[str, float]) -> np.ndarray:
    """Check a full parameter dict and pack it into the kernel's float64 array."""
    unknown = sorted(set(values) - set(PARAM_INDEX))
    if unknown:
        raise ValueError(f"unknown EMA parameter(s): {', '.join(unknown)}")
    v = {**DEFAULTS, **values}
    _positive(v, "motor.resistance", "motor.inductance_d", "motor.inductance_q", "motor.pole_pairs",
              "motor.inertia", "motor.current_limit", "motor.speed_limit", "inverter.dc_voltage",
              "inverter.carrier_frequency", "inverter.substeps_per_carrier", "control.current.sample_rate",
              "control.speed.sample_rate", "control.position.sample_rate", "prsm.lead",
              "prsm.contact_stiffness", "prsm.moving_mass", "prsm.friction.stribeck_speed",
              "prsm.friction.sign_speed", "anchorage.stiffness", "anchorage.housing_mass", "solver.max_substep")
    for n in ("prsm.clearance", "prsm.contact_damping", "anchorage.damping", "motor.viscous_friction",
              "coupling.stiffness", "coupling.damping"):
        if v[n] < 0.0:
            raise ValueError(f"parameter '{n}' must be >= 0, got {v[n]!r}")
    _positive(v, "iron.flux_density", "inverter.switching_reference_current", "inverter.switching_reference_voltage",
              "thermal.ambient", "motor.reference_temperature", *(n for n in v if n.startswith(("thermal.capacity.",
                                                                                                "thermal.resistance."))))
    for n in ("iron.mass", "iron.hysteresis_coefficient", "iron.hysteresis_exponent", "iron.eddy_coefficient",
              "iron.excess_coefficient", "inverter.igbt.threshold_voltage", "inverter.igbt.resistance",
              "inverter.diode.threshold_voltage", "inverter.diode.resistance", "inverter.switching_energy"):
        if v[n] < 0.0:
            raise ValueError(f"parameter '{n}' must be >= 0, got {v[n]!r}")
    for n in SWITCHES:
        if v[n] not in (0.0, 1.0):
            raise ValueError(f"parameter '{n}' is a switch: 0 or 1, got {v[n]!r}")
    _divisor(v, "control.current.sample_rate", "control.speed.sample_rate")
    _divisor(v, "control.current.sample_rate", "control.position.sample_rate")
    return np.array([v[p.name] for p in PARAMETERS], dtype=np.float64)


def table_markdown() -> str:
    """The defaults as a markdown table (docs/ema.md is generated from this)."""
    rows = ["| name | value | unit | tag | description |", "|---|---|---|---|---|"]
    for p in PARAMETERS:
        rows.append(f"| `{p.name}` | {p.value:.6g} | {p.unit} | {p.tag} | {p.description} |")
    return "\n".join(rows)
