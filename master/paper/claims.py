"""The paper's qualitative claims ([A24] sections 4-5), each checked on our runs.

A claim: its text (with where the paper says it), the cases it needs, and a check
f(S) -> (holds, evidence) with S the dict case name -> paper_cases.Series.  Evidence gives our
numbers in the paper's units.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

from .cases import alpha_pulses, alpha_rel, alpha_rms, omega_fluctuation, omega_rel


@dataclass(frozen=True)
class Claim:
    text: str
    cases: tuple[str, ...]
    check: Callable


def _fmt(values, unit="") -> str:
    return " / ".join(f"{v:.4g}" for v in values) + (f" {unit}" if unit else "")


def _falling(v) -> bool:
    return all(a > b for a, b in zip(v, v[1:]))


def _rising(v) -> bool:
    return all(a < b for a, b in zip(v, v[1:]))


T4 = tuple(f"table4_{f}hz" for f in (1, 2, 4))
T5 = tuple(f"table5_{f}hz" for f in (1, 2, 4))
S51 = tuple(f"s51_prsm_{k}" for k in ("3e8", "5e7", "1e7"))
S52 = tuple(f"s52_anchorage_{k}" for k in ("3e8", "5e7", "1e7"))
S53 = tuple(f"s53_backlash_{b}" for b in ("0p05mm", "0p1mm", "0p5mm"))
JOINTS = ("j1", "j12", "j123", "j1234")


def _amp_fall(cases):
    def check(S):
        x = [S[c].x_amp() for c in cases]
        th = [S[c].theta_amp() for c in cases]
        return _falling(x) and _falling(th), f"x {_fmt(x, 'mm')}; theta {_fmt(th, 'deg')} at 1/2/4 Hz"
    return check


def _alpha_rise(cases):
    def check(S):
        a = [S[c].alpha_peak() for c in cases]
        return _rising(a), f"alpha peak {_fmt(a, 'deg/s2')} at 1/2/4 Hz"
    return check


def _load_lowers_amplitudes(S):
    x4, x5 = [S[c].x_amp() for c in T4], [S[c].x_amp() for c in T5]
    t4, t5 = [S[c].theta_amp() for c in T4], [S[c].theta_amp() for c in T5]
    ok = all(b < a for a, b in zip(x4 + t4, x5 + t5))
    return ok, f"x no load {_fmt(x4)} vs 500 N.m {_fmt(x5)} mm; theta {_fmt(t4)} vs {_fmt(t5)} deg"


def _load_lowers_alpha(S):
    a4, a5 = [S[c].alpha_peak() for c in T4], [S[c].alpha_peak() for c in T5]
    return all(b < a for a, b in zip(a4, a5)), f"alpha peak no load {_fmt(a4)} vs 500 N.m {_fmt(a5)} deg/s2"


def _alpha_peak_near_reversal(S):
    out = []
    for c in T4:
        s = S[c]
        m = s.t_alpha >= s.start()
        i = abs(s.alpha[m]).argmax()
        ti = s.t_alpha[m][i]
        th = abs(s.theta[abs(s.t - ti).argmin()])
        amp = 0.5 * (s.theta[s.t >= s.start()].max() - s.theta[s.t >= s.start()].min())
        out.append(th / amp)
    return all(r > 0.7 for r in out), f"|theta| / amplitude at the alpha peak: {_fmt(out)} at 1/2/4 Hz (> 0.7: near a reversal)"


def _stiffness_small_on_x(cases):
    def check(S):
        x = [S[c].x_amp() for c in cases]
        th = [S[c].theta_amp() for c in cases]
        spread = max((max(v) - min(v)) / max(v) for v in (x, th))
        return spread < 0.005 and x[0] >= x[-1], (f"x {_fmt(x, 'mm')}, theta {_fmt(th, 'deg')}; "
                                                  f"largest spread {100 * spread:.3f} %")
    return check


def _rising_rel(cases, fn, label, ideal="s5_ideal_1e8"):
    def check(S):
        v = [fn(S[c], S[ideal]) for c in cases]
        return _rising(v), f"{label} {_fmt(v, '%')} for {' / '.join(cases)}"
    return check


def _prsm_effect_order(S):
    """alpha changes most, then omega, least theta and x: the spread over the sweep, relative."""
    def spread(vals):
        return (max(vals) - min(vals)) / max(abs(v) for v in vals)
    sa = spread([S[c].alpha_peak() for c in S51])
    sw = spread([S[c].omega_peak() for c in S51])
    sx = max(spread([S[c].x_amp() for c in S51]), spread([S[c].theta_amp() for c in S51]))
    return sa > sw > sx, f"relative spread over 3e8/5e7/1e7: alpha {100 * sa:.3g} %, omega {100 * sw:.3g} %, x/theta {100 * sx:.3g} %"


def _5e7_close_to_3e8(S):
    ideal = S["s5_ideal_1e8"]
    out = []
    for cases in (S51, S52):
        r = [alpha_rms(S[c], ideal) for c in cases]
        out.append((abs(r[1] - r[0]) < abs(r[2] - r[0]), r))
    return all(o for o, _ in out), "alpha RMS index " + "; ".join(
        f"{name} {_fmt(r, '%')}" for name, (_, r) in zip(("PRSM", "anchorage"), out))


def _backlash_pulses(S):
    ideal = S["s5_ideal_1e8"]
    peaks = [S[c].alpha_peak() for c in S53]
    pulses = [alpha_pulses(S[c], ideal) for c in S53]
    return _rising(peaks) and _rising(pulses), (f"alpha peak {_fmt(peaks, 'deg/s2')}, pulses > 200 deg/s2 from the "
                                                f"ideal {_fmt(pulses)} for backlash 0.05/0.1/0.5 mm")


def _backlash_over_stiffness(S):
    ideal = S["s5_ideal_1e8"]
    b = alpha_rms(S["s53_backlash_0p5mm"], ideal)
    k = max(alpha_rms(S[c], ideal) for c in S51 + S52)
    return b > k, f"alpha RMS index: backlash 0.5 mm {b:.4g} %, largest of the stiffness sweeps {k:.4g} %"


def _four_joints_largest(S):
    out = {}
    for model in ("ideal_drive", "ema"):
        ideal = S[f"s54_{model}_ideal"]
        out[model] = [omega_rel(S[f"s54_{model}_{j}"], ideal) for j in JOINTS]
    ok = all(v[3] == max(v) for v in out.values())
    return ok, "; ".join(f"{m}: omega rel. error {_fmt(v, '%')} for 1/2/3/4 joints" for m, v in out.items())


def _three_below_two(S):
    out = {}
    for model in ("ideal_drive", "ema"):
        ideal = S[f"s54_{model}_ideal"]
        out[model] = [omega_rel(S[f"s54_{model}_{j}"], ideal) for j in ("j12", "j123")]
    ok = all(v[1] < v[0] for v in out.values())
    return ok, "; ".join(f"{m}: omega rel. error 2 joints {v[0]:.4g} %, 3 joints {v[1]:.4g} %" for m, v in out.items())


def _cosim_lower_peak_larger_error(S):
    ok, ev = True, []
    for j in JOINTS:
        n, e = S[f"s54_ideal_drive_{j}"], S[f"s54_ema_{j}"]
        rn = omega_rel(n, S["s54_ideal_drive_ideal"])
        re = omega_rel(e, S["s54_ema_ideal"])
        ok &= e.omega_peak() < n.omega_peak() and re > rn
        ev.append(f"{j}: peak {e.omega_peak():.4g} vs {n.omega_peak():.4g} deg/s, error {re:.3g} vs {rn:.3g} %")
    return ok, "co-simulation vs without EMA: " + "; ".join(ev)


def _alpha_rises_with_joints(S):
    ok, ev = True, []
    for model in ("ideal_drive", "ema"):
        ideal = S[f"s54_{model}_ideal"]
        p = [S[f"s54_{model}_{j}"].alpha_peak() for j in JOINTS]
        r = [alpha_rms(S[f"s54_{model}_{j}"], ideal) for j in JOINTS]
        ok &= _rising(p) and _rising(r)
        ev.append(f"{model}: alpha peak {_fmt(p, 'deg/s2')}, RMS index {_fmt(r, '%')}")
    return ok, "; ".join(ev)


def _no_ema_peak_higher_rms_lower(S):
    ok, ev = True, []
    for j in JOINTS:
        n, e = S[f"s54_ideal_drive_{j}"], S[f"s54_ema_{j}"]
        rn, re = alpha_rms(n, S["s54_ideal_drive_ideal"]), alpha_rms(e, S["s54_ema_ideal"])
        ok &= n.alpha_peak() > e.alpha_peak() and rn < re
        ev.append(f"{j}: peak {n.alpha_peak():.4g} vs {e.alpha_peak():.4g}, RMS {rn:.3g} vs {re:.3g} %")
    return ok, "without EMA vs co-simulation: " + "; ".join(ev)


def _flexibility_reduces(S):
    ok, ev = True, []
    for model in ("ideal_drive", "ema"):
        ideal = S[f"s54_{model}_ideal"]
        r, f = S[f"s54_{model}_j1"], S[f"s55_{model}_j1_flexible"]
        pr, pf, rr, rf = r.alpha_peak(), f.alpha_peak(), alpha_rms(r, ideal), alpha_rms(f, ideal)
        ok &= pf < pr and rf < rr
        ev.append(f"{model}: peak rigid {pr:.4g} / flexible {pf:.4g} deg/s2, RMS {rr:.3g} / {rf:.3g} %")
    return ok, "; ".join(ev)


def _cosim_rms_higher_both(S):
    ok, ev = True, []
    for rod, case in (("rigid", "s54_{}_j1"), ("flexible", "s55_{}_j1_flexible")):
        rn = alpha_rms(S[case.format("ideal_drive")], S["s54_ideal_drive_ideal"])
        re = alpha_rms(S[case.format("ema")], S["s54_ema_ideal"])
        ok &= re > rn
        ev.append(f"{rod}: co-simulation {re:.3g} % vs without EMA {rn:.3g} %")
    return ok, "; ".join(ev)


LOADS = (500, 1000, 2000)


def _load_rel_error_grows(S):
    v = [omega_rel(S[f"s56_load{T}"], S["s54_ema_ideal"]) for T in LOADS]  # the no-load ideal (Fig. 24b)
    return _rising(v), f"omega rel. error against the no-load ideal {_fmt(v, '%')} at 500/1000/2000 N.m"


def _load_reduces_rms(S):
    r0 = alpha_rms(S["s54_ema_j1"], S["s54_ema_ideal"])
    r = [alpha_rms(S[f"s56_load{T}"], S[f"s56_load{T}_ideal"]) for T in LOADS]
    return all(x < r0 for x in r), f"alpha RMS index no load {r0:.4g} %, loaded {_fmt(r, '%')}"


def _too_much_load(S):
    r = [alpha_rms(S[f"s56_load{T}"], S[f"s56_load{T}_ideal"]) for T in LOADS]
    return r[2] > r[1], f"alpha RMS index 1000 N.m {r[1]:.4g} %, 2000 N.m {r[2]:.4g} %"


def _load_smooths_omega(S):
    f0 = omega_fluctuation(S["s54_ema_j1"], S["s54_ema_ideal"])
    f = [omega_fluctuation(S[f"s56_load{T}"], S[f"s56_load{T}_ideal"]) for T in LOADS]
    return all(x < f0 for x in f), f"RMS(omega - omega_ideal) no load {f0:.4g} deg/s, loaded {_fmt(f, 'deg/s')}"


CLAIMS: tuple[Claim, ...] = (
    Claim("Table 4 / sec. 4: without load, the EMA displacement and shaft angle amplitudes fall as the command "
          "frequency rises", T4, _amp_fall(T4)),
    Claim("Table 4 / sec. 4: without load, the shaft angular acceleration peak rises with the command frequency",
          T4, _alpha_rise(T4)),
    Claim("Table 5: under 500 N.m, displacement and angle amplitudes fall with frequency", T5, _amp_fall(T5)),
    Claim("Table 5: under 500 N.m, the acceleration peak rises with frequency", T5, _alpha_rise(T5)),
    Claim("Sec. 4: under load the displacement and angle amplitudes are lower than without load (at 1, 2 and 4 Hz)",
          T4 + T5, _load_lowers_amplitudes),
    Claim("Sec. 4: under load the acceleration fluctuation amplitude is lower than without load", T4 + T5,
          _load_lowers_alpha),
    Claim("Sec. 4: the acceleration pulses are largest near the reversing position", T4, _alpha_peak_near_reversal),
    Claim("Sec. 5.1: EMA displacement and shaft angle are barely affected by the PRSM stiffness, and their "
          "attenuation grows as the stiffness falls", S51, _stiffness_small_on_x(S51)),
    Claim("Sec. 5.1: the angular-velocity fluctuation peak and its error against the ideal grow as the PRSM "
          "stiffness falls", S51 + ("s5_ideal_1e8",), _rising_rel(S51, omega_rel, "omega rel. error")),
    Claim("Sec. 5.1: the lower the PRSM stiffness, the stronger the acceleration oscillation (RMS index)",
          S51 + ("s5_ideal_1e8",), _rising_rel(S51, alpha_rms, "alpha RMS index")),
    Claim("Sec. 5.1: the PRSM stiffness affects the acceleration most, then the velocity, and the angle and "
          "displacement least", S51, _prsm_effect_order),
    Claim("Sec. 5.2: the velocity error against the ideal grows as the anchorage stiffness falls",
          S52 + ("s5_ideal_1e8",), _rising_rel(S52, omega_rel, "omega rel. error")),
    Claim("Sec. 5.2: the acceleration error against the ideal grows as the anchorage stiffness falls",
          S52 + ("s5_ideal_1e8",), _rising_rel(S52, alpha_rel, "alpha rel. error")),
    Claim("Sec. 5.3: at 5e7 N/m (PRSM or anchorage) the response differs little from 3e8 N/m; at 1e7 it does",
          S51 + S52 + ("s5_ideal_1e8",), _5e7_close_to_3e8),
    Claim("Sec. 5.3: a larger PRSM backlash gives larger and more frequent acceleration pulses",
          S53 + ("s5_ideal_1e8",), _backlash_pulses),
    Claim("Sec. 5.3: the PRSM backlash affects the acceleration more than the stiffnesses do",
          S51 + S52 + S53 + ("s5_ideal_1e8",), _backlash_over_stiffness),
    Claim("Table 6: with four clearance joints the velocity error is the largest (both models)",
          tuple(f"s54_{m}_{j}" for m in ("ideal_drive", "ema") for j in JOINTS + ("ideal",)), _four_joints_largest),
    Claim("Table 6: because of the fixed component in joint 3, three clearance joints give a smaller velocity error "
          "than two (both models)",
          tuple(f"s54_{m}_{j}" for m in ("ideal_drive", "ema") for j in ("j12", "j123", "ideal")), _three_below_two),
    Claim("Table 6: the co-simulation gives a lower velocity peak and a larger relative error than the model "
          "without the EMA", tuple(f"s54_{m}_{j}" for m in ("ideal_drive", "ema") for j in JOINTS + ("ideal",)),
          _cosim_lower_peak_larger_error),
    Claim("Table 7: the acceleration peak and RMS index rise with the number of clearance joints (both models)",
          tuple(f"s54_{m}_{j}" for m in ("ideal_drive", "ema") for j in JOINTS + ("ideal",)),
          _alpha_rises_with_joints),
    Claim("Table 7: without the EMA the acceleration peak is higher and the RMS index lower than in the "
          "co-simulation", tuple(f"s54_{m}_{j}" for m in ("ideal_drive", "ema") for j in JOINTS + ("ideal",)),
          _no_ema_peak_higher_rms_lower),
    Claim("Table 8 / sec. 5.5: the flexible auxiliary rod lowers the acceleration peak and RMS index (both models)",
          tuple(f"s5{n}_{m}_{c}" for m in ("ideal_drive", "ema") for n, c in (("4", "j1"), ("5", "j1_flexible"),
                                                                            ("4", "ideal"))),
          _flexibility_reduces),
    Claim("Table 8: the co-simulation's RMS index is higher than without the EMA, rigid and flexible",
          tuple(f"s5{n}_{m}_{c}" for m in ("ideal_drive", "ema") for n, c in (("4", "j1"), ("5", "j1_flexible"),
                                                                            ("4", "ideal"))),
          _cosim_rms_higher_both),
    Claim("Sec. 5.6: the greater the load, the larger the velocity error against the ideal",
          ("s54_ema_ideal",) + tuple(f"s56_load{T}" for T in LOADS), _load_rel_error_grows),
    Claim("Sec. 5.6: the load lowers the acceleration RMS index (absorbs the impact energy)",
          ("s54_ema_j1", "s54_ema_ideal") + tuple(f"s56_load{T}{s}" for T in LOADS for s in ("", "_ideal")),
          _load_reduces_rms),
    Claim("Sec. 5.6: under load the velocity oscillation disappears (smaller deviation from the ideal)",
          ("s54_ema_j1", "s54_ema_ideal") + tuple(f"s56_load{T}{s}" for T in LOADS for s in ("", "_ideal")),
          _load_smooths_omega),
    Claim("Sec. 5.6: too large a load costs accuracy again (RMS index at 2000 N.m above 1000 N.m)",
          tuple(f"s56_load{T}{s}" for T in LOADS for s in ("", "_ideal")), _too_much_load),
)


def evaluate(S: dict) -> list[dict]:
    """Records {"claim", "holds", "evidence"} for every claim whose cases are all in S."""
    out = []
    for c in CLAIMS:
        if all(k in S for k in c.cases):
            holds, evidence = c.check(S)
            out.append({"claim": c.text, "holds": bool(holds), "evidence": evidence})
    return out
