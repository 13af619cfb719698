"""The `flapcosim` command: parses, dispatches, and turns errors into one line and an exit code.

Exit codes: 0 success (an FMU may end the run early); 1 the simulation failed; 2 bad input;
130 / 143 stopped by SIGINT / SIGTERM at the end of a macro step.  A traceback only
with --debug.  Heavy modules are imported inside each verb.
"""

from __future__ import annotations

import argparse
import signal
import sys
from pathlib import Path

from .cosim import interrupt
from .cosim.errors import FlapcosimError, InputError, Interrupted, one_line


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # usage errors: one line, exit 2
        raise InputError(f"{self.prog}: {message}")


def _warn_ignored(sc) -> None:
    """SSP 1.0 ignores bound parameter names that match nothing; say which (run.json lists them too)."""
    for name in (sc.resolved.get("ssp") or {}).get("ignored_parameters", []):
        print(f"flapcosim: warning: {sc.file}: {name}: matches no connector or variable, ignored", file=sys.stderr)


def cmd_run(a) -> int:
    from .cosim.runner import run_scenario, stderr_log
    from .cosim.overrides import parse_set
    from .cosim.scenario_files import load

    sc = load(a.scenario, parse_set(a.set), a.stop_time, a.step, isolate=a.isolate)
    if not a.quiet:
        _warn_ignored(sc)
    out = Path(a.out) if a.out else Path("results") / sc.name
    res = run_scenario(sc, out, progress=not a.quiet, log=None if a.quiet else stderr_log, force=a.force)
    if a.plot and res.rows:  # a failed run's rows too: they show where it went wrong
        from .cosim.plot import plot_runs

        print(plot_runs(out, out_file=out / "plot.png"))
    if res.status == "interrupted":
        print(f"flapcosim: {one_line(res.message)}; results up to there in {out}", file=sys.stderr)
        return interrupt.exit_code(signal.Signals[res.info["signal"]])
    if res.ok:
        if not a.quiet:
            rtf = res.simulated_time() / res.wall_time if res.wall_time > 0 else float("nan")
            st = res.info["step_statistics"]
            steps = (f"{res.steps_done} steps of {sc.experiment.step:g} s" if not sc.experiment.adaptive else
                     f"{res.steps_done} adaptive steps (mean {st['mean_step']:.3g} s, {st['rejected_steps']} rejected)")
            ended = f" ({res.message})" if res.status == "terminated" else ""
            print(f"{sc.name}: {steps} in {res.wall_time:.2f} s (real-time factor {rtf:.3g}){ended}; results in {out}")
        return 0
    print(f"flapcosim: simulation failed: {one_line(res.message)} (results up to t={res.failed_at:.9g} s in {out})",
          file=sys.stderr)
    return 1


def cmd_check(a) -> int:
    from .cosim.budget import estimate, oversized
    from .cosim.runner import check_scenario
    from .cosim.overrides import parse_set
    from .cosim.scenario_files import load

    sc = load(a.scenario, parse_set(a.set), step=a.step)
    _warn_ignored(sc)
    system = check_scenario(sc)
    print(f"{sc.file}: ok: {len(system.models)} instances, {len(system.connections)} connections, "
          f"{len(system.master_inputs)} master inputs, {len(system.recorded)} recorded variables")
    print(f"  {estimate(system).describe()}")
    why = oversized(system, None)
    if why:
        print(f"  run refuses it without --force: {why}")
    return 0


def cmd_info(a) -> int:
    from .cosim.fmi import read_model

    m = read_model(Path(a.fmu))
    print(f"{m.path}\n  model {m.model_name} (identifier {m.identifier}), FMI {m.fmi_version}, "
          f"{m.generation_tool or 'unknown tool'}")
    print("  capabilities: " + ", ".join(f"{k}={'yes' if v else 'no'}" for k, v in m.capabilities.items()))
    if m.sampled_inputs:
        print("  sampled at each step's start (held at t_n under extrapolation): " + ", ".join(m.sampled_inputs))
    rows = [("name", "causality", "variability", "type", "unit", "start", "description")]
    for v in m.variables.values():
        rows.append((v.name, v.causality, v.variability, v.type, v.unit or "",
                     "" if v.start is None else str(v.start), v.description or ""))
    widths = [max(len(r[i]) for r in rows) for i in range(6)]
    for r in rows:
        print("  " + "  ".join(c.ljust(w) for c, w in zip(r[:6], widths)) + "  " + r[6])
    return 0


def cmd_build(a) -> int:
    from .fmutools import project_fmus

    names = project_fmus.PRODUCT_FMUS if a.which == "all" else None
    if names is None:
        try:
            names = (project_fmus.by_cli_name(a.which).identifier,)
        except KeyError:
            choices = ", ".join(["all"] + [p.cli_name for p in project_fmus.REGISTRY.values()])
            raise InputError(f"flapcosim build: unknown FMU {a.which!r} (choose from {choices})") from None
    out = Path(a.out)
    for ident in names:
        p = project_fmus.REGISTRY[ident]
        if not project_fmus.available(p):
            raise InputError(f"flapcosim build: {ident} has no sources in this installation")
        try:
            path = project_fmus.build(ident, out)
        except project_fmus.fmubuild.BuildError as e:
            raise InputError(str(e)) from None
        print(path)
    return 0


# Verbs that live in their own modules: each has add_arguments(parser) and
# run(args) -> exit code, and keeps its top-level imports light (numpy at most).
MODULE_VERBS = {
    "sweep": ("flapcosim.sweeps.sweep", "run a parameter sweep on local processes or a Dask cluster"),
    "compare": ("flapcosim.sweeps.compare", "compare a sweep's or a report's metrics with a stored reference"),
    "report": ("flapcosim.paper.report", "reproduce the paper's results and write a report"),
    "export-ssp": ("flapcosim.interop.ssp_export", "export a scenario as an SSP 1.0 package"),
    "plot": ("flapcosim.cosim.plot", "plot a run's results (and other runs against it)"),
    "validate": ("flapcosim.interop.validate", "check an FMU: the project's checks and fmpy's"),
    "env": ("flapcosim.interop.hostenv", "print what a C host needs to run a pythonfmu FMU"),
}


def _add_module_verbs(sub) -> None:
    import importlib
    import importlib.util

    for verb, (module, help_) in MODULE_VERBS.items():
        if importlib.util.find_spec(module) is None:
            continue  # not written yet
        mod = importlib.import_module(module)
        sp = sub.add_parser(verb, help=help_)
        mod.add_arguments(sp)
        sp.set_defaults(func=mod.run)


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(prog="flapcosim", description="FMI 2.0 co-simulation of an electromechanical flap actuation system")
    p.add_argument("--debug", action="store_true", help="show tracebacks")
    sub = p.add_subparsers(dest="verb", required=True, parser_class=_Parser)

    r = sub.add_parser("run", help="run a scenario")
    r.add_argument("scenario")
    r.add_argument("--out", help="results folder (default results/<name>)")
    r.add_argument("--set", action="append", metavar="INSTANCE.VARIABLE=VALUE", help="override a parameter")
    r.add_argument("--stop-time", type=float)
    r.add_argument("--step", type=float, help="communication step [s]")
    r.add_argument("--quiet", action="store_true", help="no progress bar, no FMU log, no summary")
    r.add_argument("--plot", action="store_true", help="write DIR/plot.png of every output after the run")
    r.add_argument("--isolate", action="store_true",
                   help="run every FMU instance in a child process of its own (a crash fails the run, not the master)")
    r.add_argument("--force", action="store_true",
                   help="run even over 1e9 macro steps or when timeseries.csv would not fit on the disk")
    r.set_defaults(func=cmd_run)

    c = sub.add_parser("check", help="load FMUs, apply parameters, validate connections; no stepping")
    c.add_argument("scenario")
    c.add_argument("--set", action="append", metavar="INSTANCE.VARIABLE=VALUE")
    c.add_argument("--step", type=float, help="communication step [s] (an SSP package without one needs it)")
    c.set_defaults(func=cmd_check)

    i = sub.add_parser("info", help="list an FMU's variables")
    i.add_argument("fmu")
    i.set_defaults(func=cmd_info)

    b = sub.add_parser("build", help="build the project's FMUs")
    b.add_argument("which", nargs="?", default="all", help="ema, linkage or all")
    b.add_argument("--out", default=".", help="folder for EMA.fmu / Linkage.fmu")
    b.set_defaults(func=cmd_build)

    _add_module_verbs(sub)

    for sp in sub.choices.values():  # --debug is accepted after the verb too
        sp.add_argument("--debug", action="store_true", default=argparse.SUPPRESS, help="show tracebacks")
    return p


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    debug = "--debug" in argv
    try:
        a = build_parser().parse_args(argv)
        return a.func(a)
    except FlapcosimError as e:
        if debug:
            raise
        problems = getattr(e, "problems", None) or [str(e)]
        kind = "" if isinstance(e, Interrupted) else "error: "
        for line in problems:
            print(f"flapcosim: {kind}{one_line(line)}", file=sys.stderr)
        return e.exit_code
    except KeyboardInterrupt:
        print("flapcosim: interrupted", file=sys.stderr)
        return 130
    except Exception as e:  # a bug of ours: still one line, the traceback on request
        if debug:
            raise
        print(f"flapcosim: internal error: {type(e).__name__}: {one_line(str(e))} (--debug shows the traceback)",
              file=sys.stderr)
        return 1


def entry() -> None:
    """The console script: `main`, then leave without interpreter teardown.

    A pythonfmu FMU loaded into this process can corrupt the heap while the
    interpreter shuts down (seen with the numba-compiled EMA: "corrupted
    double-linked list", exit 134, after all results were written).  Every file
    is closed by then, so the process ends with os._exit and keeps its exit code.
    """
    import os

    code = main()
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(code)
