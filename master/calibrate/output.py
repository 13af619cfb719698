"""What a calibration leaves in DIR: calibrated.toml (and calibrated/<scenario>.toml for the targets'
other scenarios), calibration.json, report.md, convergence.png and fit_<target>.png.

calibrated.toml `extends` the original scenario and sets the fitted values, written as Python's
repr of the very floats the best evaluation ran (TOML reads them back exactly).  `verify` runs the
calibrated files themselves into DIR/best/ and compares their train residuals with the best
evaluation's, bit for bit; the held-out targets' "after" come from those runs.
"""

from __future__ import annotations

import json
import math
import os
from pathlib import Path

from ..cosim.overrides import split_override_key
from ..cosim.scenario_files import load_raw
from .targets import evaluate_target


def _q(s: str) -> str:
    return json.dumps(s)  # a TOML basic string


def calibrated_files(problem, values, out: Path) -> dict[str, Path]:
    """Write a calibrated scenario per run (DIR/calibrated.toml for the default scenario); run key -> path."""
    paths = {}
    default_key = next((k for k, r in problem.runs.items() if r.file == problem.scenario), None)
    todo = list(problem.runs.items())
    if default_key is None:  # the default scenario serves no target: it gets its calibrated file all the same
        from .problem import Run

        todo.append(("__default__", Run("__default__", problem.scenario, load_raw(problem.scenario))))
    for k, r in todo:
        path = out / "calibrated.toml" if r.file == problem.scenario else out / "calibrated" / f"{k}.toml"
        path.parent.mkdir(parents=True, exist_ok=True)
        lines = [f"# flapcosim calibrate {problem.file.name}: the best evaluation's values on {r.file.name}",
                 f"extends = {_q(os.path.relpath(r.file, path.parent))}", ""]
        by_inst: dict[str, list] = {}
        for f, v in zip(problem.free, values):
            for key in f.keys:
                _, inst, _, var = split_override_key(key)
                if inst in (r.data.get("fmus") or {}):
                    by_inst.setdefault(inst, []).append((var, v))
        for inst, pairs in by_inst.items():
            lines.append(f"[fmus.{_q(inst)}.parameters]")
            lines += [f"{_q(var)} = {float(v)!r}" for var, v in pairs]
            lines.append("")
        original = (load_raw(r.file).get("outputs") or {}).get("variables")
        wanted = (r.data.get("outputs") or {}).get("variables")
        if wanted is not None and wanted != original:  # the targets' variables, recorded
            lines += ["[outputs]", f"variables = [{', '.join(_q(v) for v in wanted)}]", ""]
        path.write_text("\n".join(lines))
        if k != "__default__":
            paths[k] = path
    return paths


def verify(ev, problem, paths: dict[str, Path], out: Path) -> dict:
    """Run the calibrated files into DIR/best/<key>; their target values and whether the train residuals
    equal the best evaluation's bit for bit."""
    import shutil

    jobs = []
    keys = list(paths)
    for k in keys:
        shutil.rmtree(out / "best" / k, ignore_errors=True)
        jobs.append({"id": f"best-{k}", "file": str(paths[k]), "data": load_raw(paths[k]), "params": {},
                     "hash": "best", "metrics": list(problem.runs[k].metrics), "out": str(out / "best" / k)})
    got, failures = {}, []
    for j, row in ev._results(jobs):
        if row.get("status") != "ok":
            failures.append(f"{keys[j]}: {row.get('message')}")
        else:
            got[keys[j]] = ev._read(jobs[j], row)
    targets, train_res, held_res = {}, [], []
    for t in problem.targets:
        if all(k in got for k in t.runs):
            e = evaluate_target(t, got, problem)
            targets[t.name] = {"value": e["value"], "met": e["met"]}
            (train_res if t.train else held_res).extend(e["residuals"])
        elif not t.train:
            held_res.append(math.nan)
    return {"targets": targets, "train_residuals": train_res, "held_out_residuals": held_res, "failures": failures}


def summary(problem, ev, result: dict, unc: dict, after: dict, status: str) -> dict:
    start = next((r for r in ev.records if r["stage"] == "start"), None)
    best = result.get("best")
    params = {}
    for i, f in enumerate(problem.free):
        params[f.key] = {"value": None if best is None else best["values"][i], "start": f.start,
                         "std_error": unc["std_error"][i], "low": f.low, "high": f.high,
                         "scale": "log" if f.log else "linear", "identifiable": bool(unc["identifiable"][i])}
    targets = []
    for t in problem.targets:
        b = (start or {}).get("targets", {}).get(t.name, {})
        a = after["targets"].get(t.name, {})
        targets.append({"name": t.name, "kind": t.kind, "set": t.set, "weight": t.weight,
                        "reference": t.value if t.kind != "series" else None, "tolerance": _tolerance(t),
                        "before": b.get("value"), "after": a.get("value"), "met_before": b.get("met"),
                        "met": a.get("met")})
    held = [t for t in problem.targets if not t.train]
    held_after = sum(r * r for r in after["held_out_residuals"]) if held else None
    reproduced = best is not None and after["train_residuals"] == best["residuals"]
    return {"status": status, "evaluations": ev.done, "reused": ev.reused,
            "failed_evaluations": sum(r["status"] != "ok" for r in ev.records),
            "parameters": params, "correlation": unc["correlation"], "noise_variance": unc["s2"],
            "degrees_of_freedom": unc["dof"], "targets": targets,
            "objective": {"train": None if best is None else best["objective"], "held_out": held_after,
                          "train_before": None if start is None else start["objective"],
                          "held_out_before": None if start is None else start["objective_held_out"]},
            "best_evaluation": None if best is None else best["eval"], "reproduced": reproduced,
            "verification_failures": after["failures"],
            "optimizer": {"global": problem.optimizer.global_method, "local": problem.optimizer.local_method,
                          "budget": ev.budget, "seed": problem.optimizer.seed, "step": problem.optimizer.step}}


def _tolerance(t):
    if t.cell is not None:
        from ..paper.data import target

        kind, tol = target(t.cell)
        return {"rel": f"±{100 * tol:g} %", "factor": f"×/÷ {tol:g}", "pp": f"±{tol:.3g} pp"}[kind]
    return t.tolerance


# -- report.md and figures ----------------------------------------------------------------------------

def figures(problem, ev, out: Path) -> list[str]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    from ..sweeps.points import read_timeseries

    names = []
    objs = [r["objective"] for r in ev.records]
    if objs:
        fig, ax = plt.subplots(figsize=(6, 3.5))
        ax.semilogy(np.arange(1, len(objs) + 1), np.minimum.accumulate(objs), "-", label="best so far")
        ax.semilogy(np.arange(1, len(objs) + 1), objs, ".", ms=3, alpha=0.5, label="each evaluation")
        ax.set_xlabel("evaluations")
        ax.set_ylabel("train objective")
        ax.legend()
        ax.grid(alpha=0.3)
        fig.tight_layout()
        fig.savefig(out / "convergence.png", dpi=110)
        plt.close(fig)
        names.append("convergence.png")
    for i, t in enumerate(problem.targets):
        if t.kind != "series":
            continue
        k = t.runs[0]
        fig, axes = plt.subplots(len(t.columns), 1, figsize=(7, 2.6 * len(t.columns)), squeeze=False)
        for ax, (var, col) in zip(axes[:, 0], t.columns.items()):
            ax.plot(t.time, t.measured[var], ".", ms=2, color="k", label=f"measured ({col})")
            for label, folder, style in (("before", out / "evaluations" / "start" / k, "--"),
                                         ("calibrated", out / "best" / k, "-")):
                ts = folder / "timeseries.csv"
                if ts.is_file():
                    columns, data = read_timeseries(ts)
                    ax.plot(data[:, 0], data[:, columns.index(var)], style, label=label)
            ax.set_xlim(t.time[0], t.time[-1])
            ax.set_ylabel(var)
            ax.legend(fontsize=8)
            ax.grid(alpha=0.3)
        axes[-1, 0].set_xlabel("time [s]")
        fig.tight_layout()
        name = f"fit_{i}_{_slug(t.name)}.png"
        fig.savefig(out / name, dpi=110)
        plt.close(fig)
        names.append(name)
    return names


def _slug(s: str) -> str:
    import re

    return re.sub(r"[^A-Za-z0-9]+", "_", s).strip("_")[:40]


def _fmt(v) -> str:
    if v is None:
        return "-"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float):
        return f"{v:.5g}"
    return str(v)


def write_report(problem, s: dict, out: Path, figs: list[str]) -> None:
    lines = [f"# Calibration {problem.name}", "",
             f"`flapcosim calibrate {problem.file}`: {s['evaluations']} evaluations ({s['reused']} reused from an "
             f"earlier run, {s['failed_evaluations']} failed and penalised), status **{s['status']}**; "
             f"optimiser {s['optimizer']['global']} + {s['optimizer']['local']}, budget {s['optimizer']['budget']}.", "",
             f"Objective (weighted least squares): train {_fmt(s['objective']['train_before'])} → "
             f"{_fmt(s['objective']['train'])}, held-out {_fmt(s['objective']['held_out_before'])} → "
             f"{_fmt(s['objective']['held_out'])}.  `flapcosim run {out / 'calibrated.toml'}` reproduces the best "
             f"evaluation: {'yes, bit for bit' if s['reproduced'] else 'NO'}.", "",
             "## Parameters", "", "| parameter | start | calibrated | std. error | bounds | scale | identifiable |",
             "|---|---|---|---|---|---|---|"]
    for k, p in s["parameters"].items():
        lines.append(f"| `{k}` | {_fmt(p['start'])} | {_fmt(p['value'])} | {_fmt(p['std_error'])} | "
                     f"[{p['low']:g}, {p['high']:g}] | {p['scale']} | {_fmt(p['identifiable'])} |")
    bad = [k for k, p in s["parameters"].items() if not p["identifiable"]]
    lines += ["", (f"**Not identifiable from these targets:** {', '.join(f'`{k}`' for k in bad)} (calibration.json, "
                   "docs/calibration.md: what this means)." if bad else "Every parameter is identifiable from the "
                   "train targets."), "", "Correlation of the estimates:", "",
              "| | " + " | ".join(f"`{k}`" for k in s["parameters"]) + " |",
              "|---|" + "---|" * len(s["parameters"])]
    for k, row in zip(s["parameters"], s["correlation"]):
        lines.append(f"| `{k}` | " + " | ".join("-" if c is None else f"{c:+.3f}" for c in row) + " |")
    lines += ["", "## Targets", "", "| target | kind | set | reference | tolerance | before | after | met before | met |",
              "|---|---|---|---|---|---|---|---|---|"]
    for t in s["targets"]:
        lines.append(f"| {t['name']} | {t['kind']} | {t['set']} | {_fmt(t['reference'])} | {_fmt(t['tolerance'])} | "
                     f"{_fmt(t['before'])} | {_fmt(t['after'])} | {_fmt(t['met_before'])} | {_fmt(t['met'])} |")
    lines += ["", "Series targets: the value is the relative RMS error of the model against the measured rows; "
              "metric and paper targets: the value itself.", ""]
    if s["verification_failures"]:
        lines += ["Runs of the calibrated files that failed: " + "; ".join(s["verification_failures"]), ""]
    lines += ["## Figures", ""] + [f"![{n}]({n})" for n in figs]
    (out / "report.md").write_text("\n".join(lines) + "\n")
