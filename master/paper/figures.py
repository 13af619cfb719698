"""PNG figures mirroring [A24] Figs. 5-25: time histories, ours against the ideal, with a detail view.

Each figure: the full record on the left, on the right a detail of 80 ms around the largest
deviation of the first case from its reference (the ideal where there is one, the command for the
displacement), else around its largest acceleration pulse.
Acceleration is the sampled metric (1 ms mean, paper_cases.ALPHA_INTERVAL).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .cases import DEG

SIGNALS = {  # name -> (label, getter(series) -> (t, y) in the paper's units)
    "x": ("EMA displacement (mm)", lambda s: (s.t, 1e3 * s.x)),
    "theta": ("shaft angle (deg)", lambda s: (s.t, DEG * s.theta)),
    "omega": ("angular velocity (deg/s)", lambda s: (s.t, DEG * s.omega)),
    "alpha": ("angular acceleration (deg/s²)", lambda s: (s.t_alpha, DEG * s.alpha)),
}

_T = [("table4", "no load", 5), ("table5", "500 N·m", 8)]
FIGURES = []  # (file stem, title, cases, signals, ideal)
for _tab, _load, _first in _T:
    for _k, _f in enumerate((1, 2, 4)):
        FIGURES.append((f"fig{_first + _k:02d}_{_tab}_{_f}hz", f"Fig. {_first + _k}: {_f} Hz, {_load}",
                        [f"{_tab}_{_f}hz"], ["x", "theta", "alpha"], None))
_S51 = [f"s51_prsm_{k}" for k in ("3e8", "5e7", "1e7")]
_S52 = [f"s52_anchorage_{k}" for k in ("3e8", "5e7", "1e7")]
_S53 = [f"s53_backlash_{b}" for b in ("0p05mm", "0p1mm", "0p5mm")]
_S54 = [f"s54_ema_{j}" for j in ("j1", "j12", "j123", "j1234")]
_S56 = ["s54_ema_j1"] + [f"s56_load{T}" for T in (500, 1000, 2000)]
FIGURES += [
    ("fig11_prsm_stiffness_x", "Fig. 11: EMA displacement, PRSM stiffness", _S51, ["x"], "s5_ideal_1e8"),
    ("fig12_prsm_stiffness_theta", "Fig. 12: shaft angle, PRSM stiffness", _S51, ["theta"], "s5_ideal_1e8"),
    ("fig13_prsm_stiffness_omega", "Fig. 13: angular velocity, PRSM stiffness", _S51, ["omega"], "s5_ideal_1e8"),
    ("fig14_prsm_stiffness_alpha", "Fig. 14: angular acceleration, PRSM stiffness", _S51, ["alpha"], "s5_ideal_1e8"),
    ("fig15_anchorage_omega", "Fig. 15: angular velocity, anchorage stiffness", _S52, ["omega"], "s5_ideal_1e8"),
    ("fig16_anchorage_alpha", "Fig. 16: angular acceleration, anchorage stiffness", _S52, ["alpha"], "s5_ideal_1e8"),
    ("fig17_backlash_omega", "Fig. 17: angular velocity, PRSM backlash", _S53, ["omega"], "s5_ideal_1e8"),
    ("fig18_backlash_alpha", "Fig. 18: angular acceleration, PRSM backlash", _S53, ["alpha"], "s5_ideal_1e8"),
    ("fig19_joints_theta", "Fig. 19: shaft angle, clearance joints", _S54, ["theta"], "s54_ema_ideal"),
    ("fig20_joints_omega", "Fig. 20: angular velocity, clearance joints", _S54, ["omega"], "s54_ema_ideal"),
    ("fig21_joints_alpha", "Fig. 21: angular acceleration, clearance joints", _S54, ["alpha"], "s54_ema_ideal"),
    ("fig22_flexible_omega", "Fig. 22: angular velocity, rigid / flexible rod",
     ["s54_ema_j1", "s55_ema_j1_flexible"], ["omega"], "s54_ema_ideal"),
    ("fig23_flexible_alpha", "Fig. 23: angular acceleration, rigid / flexible rod",
     ["s54_ema_j1", "s55_ema_j1_flexible"], ["alpha"], "s54_ema_ideal"),
    ("fig24_load_omega", "Fig. 24: angular velocity, load (dashed: the no-load ideal)", _S56, ["omega"],
     "s54_ema_ideal"),
    ("fig25_load_alpha", "Fig. 25: angular acceleration, load (dashed: the no-load ideal)", _S56, ["alpha"],
     "s54_ema_ideal"),
]


def _detail_window(t, y, t_ref, y_ref, start):
    m = t >= start
    dev = np.abs(y[m] - np.interp(t[m], t_ref, y_ref))
    tc = t[m][dev.argmax()]
    return tc - 0.04, tc + 0.04


def _band_values(bands, cases, sig, lo, hi) -> list:
    """The bands' values within [lo, hi], so that the axis limits take them in."""
    out = []
    for c in cases:
        if bands and (c, sig) in bands:
            t, p05, p95 = bands[(c, sig)]
            m = (t >= lo) & (t <= hi)
            out += [p05[m], p95[m]]
    return out


def make_figures(S: dict, out: Path, bands: dict | None = None) -> list[Path]:
    """The figures; `bands` ((case, signal) -> (t, p05, p95), an ensemble's) are drawn behind the curves."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out.mkdir(parents=True, exist_ok=True)
    written = []
    for stem, title, cases, signals, ideal in FIGURES:
        if not all(c in S for c in cases) or (ideal and ideal not in S):
            continue
        fig, axes = plt.subplots(len(signals), 2, figsize=(11, 2.6 * len(signals) + 0.6), squeeze=False,
                                 gridspec_kw={"width_ratios": (2.2, 1)})
        for row, sig in enumerate(signals):
            label, get = SIGNALS[sig]
            first = S[cases[0]]
            if ideal:
                t_ref, y_ref = get(S[ideal])
            elif sig == "x" and first.command is not None:
                t_ref, y_ref = first.t, 1e3 * first.command
            else:
                t_ref, y_ref = get(first)
            t0, y0 = get(first)
            if ideal or (sig == "x" and first.command is not None):
                lo, hi = _detail_window(t0, y0, t_ref, y_ref, first.start())
            else:  # no reference: the detail shows the largest acceleration pulse
                lo, hi = _detail_window(first.t_alpha, first.alpha, first.t_alpha, 0 * first.alpha, first.start())
            for ax, detail in ((axes[row, 0], False), (axes[row, 1], True)):
                if ideal or (sig == "x" and first.command is not None):
                    ax.plot(t_ref, y_ref, "k--", lw=0.9, label="ideal" if ideal else "command")
                for c in cases:
                    t, y = get(S[c])
                    line, = ax.plot(t, y, lw=0.7, label=c)
                    if bands and (c, sig) in bands:
                        tb, lo_b, hi_b = bands[(c, sig)]
                        ax.fill_between(tb, lo_b, hi_b, color=line.get_color(), alpha=0.25, lw=0,
                                        zorder=line.get_zorder() - 1, label=f"{c}: 5–95 % of members")
                if not detail:  # the start-up (a loaded EMA settling) would dwarf the window's detail
                    ys = np.concatenate([get(S[c])[1][get(S[c])[0] >= first.start()] for c in cases]
                                        + _band_values(bands, cases, sig, first.start(), np.inf))
                    pad = 0.15 * (ys.max() - ys.min() + 1e-12)
                    ax.set_ylim(ys.min() - pad, ys.max() + pad)
                if detail:
                    ax.set_xlim(lo, hi)
                    ys = np.concatenate([get(S[c])[1][(get(S[c])[0] >= lo) & (get(S[c])[0] <= hi)] for c in cases]
                                        + _band_values(bands, cases, sig, lo, hi))
                    if ys.size:
                        pad = 0.1 * (ys.max() - ys.min() + 1e-12)
                        ax.set_ylim(ys.min() - pad, ys.max() + pad)
                    ax.set_title("detail", fontsize=8)
                else:
                    ax.set_ylabel(label, fontsize=8)
                ax.tick_params(labelsize=7)
                ax.grid(alpha=0.3)
            axes[row, 0].legend(fontsize=6, loc="upper right")
        for ax in axes[-1]:
            ax.set_xlabel("time (s)", fontsize=8)
        fig.suptitle(f"{title} (flapcosim)", fontsize=10)
        fig.tight_layout()
        path = out / f"{stem}.png"
        fig.savefig(path, dpi=90)
        plt.close(fig)
        written.append(path)
    return written
