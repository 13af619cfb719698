"""`flapcosim report cosim-error`: the co-simulation's deviation from the monolithic reference.

The 2 Hz case with one clearance joint (scenarios/paper/s54_ema_j1.toml) is run
- monolithically (flapcosim.paper.monolithic, rtol 1e-8, and 1e-9 to show the reference has converged);
- as a co-simulation for every communication step in STEPS, Jacobi and Gauss-Seidel,
  extrapolation 0 and 1.
Deviations over the window (the last two cycles), in the report's metrics:
- shaft angle: |peak - peak_ref| / peak_ref, and the waveform error max|theta - theta_ref| / peak_ref;
- acceleration: |peak - peak_ref| / peak_ref of the sampled alpha (1 ms mean; needs outputs at
  0.5 ms or finer, so not for a 1 ms step), and its RMS index against the reference.
Writes DIR/cosim_error.json, DIR/report.md, DIR/figures/cosim_error.png.

A full `report paper` runs the study on REPORT_STEPS, in the pool of its cases (flapcosim.paper.report),
and its run of CASE stands for the study's run at the default setting.
"""

from __future__ import annotations

import json
import math
import sys
import time
from pathlib import Path

import numpy as np

CASE = "s54_ema_j1"
STEPS = (1e-3, 5e-4, 2e-4, 1e-4, 5e-5, 2e-5, 1e-5)
SCHEMES = tuple((alg, ex) for alg in ("jacobi", "gauss-seidel") for ex in (0, 1))
# `report paper` stops at 5e-5 s: its eight runs at 2e-5 and 1e-5 s were 41 % of the report's CPU
# time, and the rows at the default step, which the paper report shows, stay as they are
# (docs/performance.md); `report cosim-error` runs every step
REPORT_STEPS = STEPS[:-2]
DEFAULT = ("gauss-seidel", 1, 1e-4)  # the paper scenarios' setting (scenarios/paper/linkage.toml)
REF_GRID = 1e-4  # the monolithic record: every controller sample
TARGETS = {"theta": 0.005, "alpha": 0.05}


def specs(steps=STEPS) -> list[tuple]:
    """The study's runs: ('mono', rtol) and ('cosim', algorithm, extrapolation, step)."""
    return [("mono", 1e-8), ("mono", 1e-9)] + [("cosim", a, e, h) for a, e in SCHEMES for h in steps]


def cost(spec) -> float:
    """A rough rank of a run's time (measured), to start the longest first: a co-simulation's grows
    about as step^-0.8, the monolithic reference's is about two of the default step's."""
    return 2.0 if spec[0] == "mono" else (DEFAULT[2] / spec[3]) ** 0.8


def _overrides(spec) -> list:
    _, alg, ex, h = spec
    over = [("experiment.algorithm", alg), ("experiment.extrapolation", ex)]
    if h < REF_GRID:
        over.append(("experiment.output_interval", REF_GRID))
    return over


def run_one(spec):
    """Worker: one of specs() -> (t, theta, omega) or error."""
    from .cases import case_path

    path = case_path(CASE)
    t0 = time.perf_counter()
    if spec[0] == "mono":
        from .monolithic import simulate

        t, rec = simulate(path, rtol=spec[1])
        return {"t": t, "theta": rec["linkage.shaft_angle"], "omega": rec["linkage.shaft_speed"],
                "wall": time.perf_counter() - t0, "ok": True}
    from ..cosim.runner import run_file

    res = run_file(path, overrides=_overrides(spec), step=spec[3])
    return {"t": res["time"], "theta": res["linkage.shaft_angle"], "omega": res["linkage.shaft_speed"],
            "wall": res.wall_time, "ok": res.ok, "message": res.message}


def same_as_case(study) -> tuple | None:
    """The spec of `study` whose run is the paper report's run of CASE (the same resolved scenario), or None."""
    from .cases import case_path
    from ..cosim.scenario_files import load

    spec = ("cosim", *DEFAULT)
    if spec not in study:
        return None
    path = case_path(CASE)
    return spec if load(path, _overrides(spec), None, spec[3]).resolved == load(path).resolved else None


def from_case(r: dict) -> dict:
    """run_one's result from cases.run_case's for CASE."""
    return {"t": r["time"], "theta": r["linkage.shaft_angle"], "omega": r["linkage.shaft_speed"],
            "wall": r["wall_time"], "ok": r["ok"], "message": r["message"]}


def _deviation(run, ref, last):
    from ..sweeps.metrics import interval_rate

    t = run["t"]
    idx = np.rint((t - ref["t"][0]) / REF_GRID).astype(int)
    if np.max(np.abs(ref["t"][idx] - t)) > 1e-9:
        raise ValueError("a co-simulation output time is not on the reference grid")
    m = t >= t[-1] - last - 1e-12
    th_ref = ref["theta"][idx]
    peak_ref = th_ref[m].max()
    out = {"theta_peak": abs(run["theta"][m].max() - peak_ref) / peak_ref,
           "theta_wave": float(np.max(np.abs(run["theta"][m] - th_ref[m])) / peak_ref),
           "alpha_peak": math.nan, "alpha_rms": math.nan}
    dt = t[1] - t[0]
    if abs(round(5e-4 / dt) * dt - 5e-4) < 1e-12:
        ta, a = interval_rate(t, run["omega"], 1e-3)
        _, a_ref = interval_rate(t, ref["omega"][idx], 1e-3)
        ma = ta >= t[-1] - last - 1e-12
        pr = np.max(np.abs(a_ref[ma]))
        out["alpha_peak"] = abs(np.max(np.abs(a[ma])) - pr) / pr
        out["alpha_rms"] = float(np.sqrt(np.mean((a[ma] - a_ref[ma]) ** 2)) / np.sqrt(np.mean(a_ref[ma] ** 2)))
    return {k: float(v) for k, v in out.items()}


def run_study(out: Path, workers=None, steps=STEPS) -> list[dict]:
    """Run the study, write DIR/cosim_error.json, DIR/report.md and DIR/figures; return the records."""
    from ..cosim import interrupt
    from ..fmutools import project_fmus
    from ..cosim.errors import Interrupted
    from ..sweeps.pool import run_jobs

    out.mkdir(parents=True, exist_ok=True)
    project_fmus.ensure_all(("EMA", "Linkage"))
    todo = sorted(specs(steps), key=cost, reverse=True)  # the longest first: no worker idles at the end
    t0 = time.perf_counter()
    results = {}
    for i, r in run_jobs(run_one, todo, workers):
        results[todo[i]] = r
        print_progress(todo[i], r, len(results), len(todo))
    if interrupt.received() is not None:
        raise Interrupted(f"co-simulation error study interrupted by {interrupt.name(interrupt.received())}: "
                          f"{len(results)} of {len(todo)} runs came back (the study does not resume)",
                          interrupt.received())
    return write_study(out, results, time.perf_counter() - t0)


def print_progress(spec, r, done: int, total: int) -> None:
    from ..sweeps.pool import JobFailed

    state = "failed" if isinstance(r, JobFailed) or not r["ok"] else f"{r['wall']:.1f} s"
    print(f"  [{done}/{total}] {spec}: {state}", file=sys.stderr)


def write_study(out: Path, results: dict, wall: float, with_cases: bool = False) -> list[dict]:
    """The records of the runs (spec -> run_one's result or a JobFailed) into DIR; return them.
    `with_cases`: they ran in the paper report's pool, and `wall` is the time of both."""
    from ..sweeps.pool import JobFailed

    out.mkdir(parents=True, exist_ok=True)
    ref, ref9 = results[("mono", 1e-8)], results[("mono", 1e-9)]
    if isinstance(ref, JobFailed) or isinstance(ref9, JobFailed):
        from ..cosim.errors import SimulationError

        raise SimulationError(f"the monolithic reference failed: {ref if isinstance(ref, JobFailed) else ref9}")
    last = 1.0  # two cycles of the 2 Hz command
    records = [{"run": "monolithic rtol 1e-9", "algorithm": "monolithic", "extrapolation": None, "step": None,
                "ok": True, "wall_time": ref9["wall"], **_deviation(ref9, ref, last)}]
    for spec in sorted((s for s in results if s[0] == "cosim"), key=lambda s: (SCHEMES.index(s[1:3]), -s[3])):
        r = results[spec]
        rec = {"run": "cosim", "algorithm": spec[1], "extrapolation": spec[2], "step": spec[3]}
        if isinstance(r, JobFailed) or not r["ok"]:
            rec.update(ok=False, message=str(r) if isinstance(r, JobFailed) else r["message"])
        else:
            rec.update(ok=True, wall_time=r["wall"], **_deviation(r, ref, last))
        records.append(rec)
    (out / "cosim_error.json").write_text(json.dumps(records, indent=1) + "\n")
    _plot(records, out / "figures")
    _markdown(records, ref, out, wall, with_cases)
    d = next(r for r in records if (r["algorithm"], r["extrapolation"], r["step"]) == DEFAULT)
    print(f"cosim-error report in {out}: default ({DEFAULT[0]}, extrapolation {DEFAULT[1]}, h = {DEFAULT[2]:g} s): "
          f"shaft angle peak {100 * d['theta_peak']:.3f} % (waveform {100 * d['theta_wave']:.3f} %), "
          f"alpha peak {100 * d['alpha_peak']:.3f} % from the monolithic result")
    return records


def summary_lines(records, link: str) -> list[str]:
    """The paper report's section: every scheme at the default step, and where the whole study is."""
    h = DEFAULT[2]
    steps = [r["step"] for r in records if r["step"] is not None]
    lines = [f"Deviation of the co-simulation from the monolithic reference (the same equations in one process, "
             f"rtol 1e-8) on `{CASE}` at h = {h:g} s; the whole study ({max(steps):g} … {min(steps):g} s) with its plot: "
             f"[{link}/report.md]({link}/report.md).  Targets at the default: shaft angle "
             f"{100 * TARGETS['theta']:g} %, α peak {100 * TARGETS['alpha']:g} %.", "",
             "| algorithm | extrapolation | θ peak | θ waveform | α peak | α RMS index |", "|---|---|---|---|---|---|"]
    for r in records:
        if r["step"] != h:
            continue
        name = f"{r['algorithm']}{' (default)' if (r['algorithm'], r['extrapolation']) == DEFAULT[:2] else ''}"
        if not r["ok"]:
            lines.append(f"| {name} | {r['extrapolation']} | failed: {r['message']} | | | |")
        else:
            lines.append(f"| {name} | {r['extrapolation']} | {_pct(r['theta_peak'])} | {_pct(r['theta_wave'])} | "
                         f"{_pct(r['alpha_peak'])} | {_pct(r['alpha_rms'])} |")
    lines += ["", f"![co-simulation error]({link}/figures/cosim_error.png)"]
    return lines


def _plot(records, folder: Path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    folder.mkdir(parents=True, exist_ok=True)
    fig, axes = plt.subplots(1, 3, figsize=(13, 4))
    for key, ax, title in (("theta_wave", axes[0], "shaft angle: max|θ − θ_ref| / peak"),
                           ("theta_peak", axes[1], "shaft angle peak: relative deviation"),
                           ("alpha_peak", axes[2], "α peak (1 ms mean): relative deviation")):
        for alg, ex in SCHEMES:
            rs = [r for r in records if r["algorithm"] == alg and r["extrapolation"] == ex and r["ok"]]
            h = np.array([r["step"] for r in rs])
            v = np.array([r[key] for r in rs])
            keep = np.isfinite(v) & (v > 0)
            ax.loglog(h[keep], v[keep], "o-", ms=4, label=f"{alg}, extrapolation {ex}")
        ax.axhline(TARGETS["alpha" if key.startswith("alpha") else "theta"], color="k", ls=":", lw=0.8,
                   label="target")
        ax.axvline(DEFAULT[2], color="grey", ls="--", lw=0.8)
        ax.set_xlabel("communication step (s)")
        ax.set_title(title, fontsize=9)
        ax.grid(alpha=0.3, which="both")
    axes[0].legend(fontsize=7)
    fig.suptitle("co-simulation vs monolithic reference, 2 Hz, J1 0.1 mm (s54_ema_j1)", fontsize=10)
    fig.tight_layout()
    fig.savefig(folder / "cosim_error.png", dpi=90)
    plt.close(fig)


def _pct(v):
    return "n/a" if v is None or not math.isfinite(v) else f"{100 * v:.3g} %"


def _markdown(records, ref, out: Path, wall: float, with_cases: bool):
    when = (f"Run in the paper report's pool with its cases: {wall:.1f} s wall for both." if with_cases
            else f"Study wall time {wall:.1f} s.")
    lines = ["# Co-simulation error against the monolithic reference", "",
             f"Case `{CASE}` (2 Hz, J1 0.1 mm, PRSM = anchorage = 3e8 N/m), window: the last two cycles.  "
             f"Reference: `flapcosim.paper.monolithic` at rtol 1e-8 ({ref['wall']:.1f} s wall).  Targets at the default "
             f"step: shaft angle within {100 * TARGETS['theta']:g} %, peak acceleration within "
             f"{100 * TARGETS['alpha']:g} %.  {when}", "",
             "| algorithm | extrapolation | step (s) | θ peak | θ waveform | α peak | α RMS index | wall (s) |",
             "|---|---|---|---|---|---|---|---|"]
    for r in records:
        if not r["ok"]:
            lines.append(f"| {r['algorithm']} | {r['extrapolation']} | {r['step']:g} | failed: {r['message']} | | | | |")
            continue
        step = "" if r["step"] is None else f"{r['step']:g}"
        lines.append(f"| {r['algorithm']} | {'' if r['extrapolation'] is None else r['extrapolation']} | {step} | "
                     f"{_pct(r['theta_peak'])} | {_pct(r['theta_wave'])} | {_pct(r['alpha_peak'])} | "
                     f"{_pct(r['alpha_rms'])} | {r['wall_time']:.1f} |")
    lines += ["", "![co-simulation error](figures/cosim_error.png)", ""]
    (out / "report.md").write_text("\n".join(lines) + "\n")
