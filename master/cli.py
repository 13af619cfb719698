"""The `flapcosim` command: parses, dispatches to each verb's module, and turns errors into one line
and an exit code.

Exit codes: 0 success (an FMU may end the run early); 1 the simulation failed; 2 bad input;
130 / 143 stopped by SIGINT / SIGTERM at the end of a macro step.  A traceback only
with --debug.  Heavy modules are imported inside each verb.
"""

from __future__ import annotations

import argparse
import sys
import warnings

from .cosim.errors import FlapcosimError, InputError, Interrupted, one_line


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # usage errors: one line, exit 2
        raise InputError(f"{self.prog}: {message}")


# Every verb lives in its package's module: each has add_arguments(parser) and
# run(args) -> exit code, and keeps its top-level imports light (numpy at most).
MODULE_VERBS = {
    "run": ("flapcosim.cosim.run_command", "run a scenario"),
    "check": ("flapcosim.cosim.check_command", "load FMUs, apply parameters, validate connections; no stepping"),
    "info": ("flapcosim.cosim.info_command", "list an FMU's variables"),
    "build": ("flapcosim.interop.build_command", "build the project's FMUs"),
    "sweep": ("flapcosim.sweeps.sweep", "run a parameter sweep on local processes or a Dask cluster"),
    "calibrate": ("flapcosim.calibrate.command", "fit FMU parameters to measured series, values or the paper's"),
    "compare": ("flapcosim.sweeps.compare", "compare a sweep's or a report's metrics with a stored reference"),
    "report": ("flapcosim.paper.report", "reproduce the paper's results and write a report"),
    "life": ("flapcosim.life.life_command", "predict the joints' wear over a mission's cycles (Archard, worn profiles)"),
    "duty": ("flapcosim.duty.duty_command", "the EMA's heating over a duty (cycle-averaged) and its energy per cycle"),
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


def _version() -> str:
    """The installed distribution's version (pyproject.toml), not a copy kept in the sources."""
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("flapcosim")
    except PackageNotFoundError:  # the sources imported without installing them
        return "unknown (not installed)"


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(prog="flapcosim", description="FMI 2.0 co-simulation of an electromechanical flap actuation system")
    p.add_argument("--debug", action="store_true", help="show tracebacks")
    p.add_argument("--version", action="version", version=f"flapcosim {_version()}",
                   help="print the installed version and exit")
    sub = p.add_subparsers(dest="verb", required=True, parser_class=_Parser)

    _add_module_verbs(sub)

    for sp in sub.choices.values():  # --debug is accepted after the verb too
        sp.add_argument("--debug", action="store_true", default=argparse.SUPPRESS, help="show tracebacks")
    return p


def _show_warning(message, category, filename, lineno, file=None, line=None):
    """A Python warning (of a library: the package's own go through System.warnings) in the CLI's voice."""
    from .cosim.errors import say

    say("warning", str(message))


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    debug = "--debug" in argv
    if not debug:  # one line, without the source path and line that Python's format gives
        warnings.showwarning = _show_warning
    try:
        a = build_parser().parse_args(argv)
        return a.func(a)
    except FlapcosimError as e:
        if debug:
            raise
        problems = getattr(e, "problems", None) or [str(e)]
        for line in getattr(e, "notes", ()):
            print(f"flapcosim: note: {one_line(line)}", file=sys.stderr)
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
