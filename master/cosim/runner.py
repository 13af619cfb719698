"""Run a scenario: build the system, initialise, step, record, write the results.

`run_scenario` is what `flapcosim run` calls and what other code (reports,
sweeps, tests) uses.  Bad input raises InputError before any FMU steps; a
failure during the run is caught, the rows computed so far are kept, and the
result says where and why it stopped: failed (an FMU fault), interrupted (a
signal, at the end of the current macro step) or terminated (an FMU ended it).
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

from . import interrupt
from .algorithm import Coupling
from .budget import refuse_oversized
from .errors import InputError, SimulationError, Terminated
from .interrupt import stop_on_signals
from .progress import Progress
from .results import LiveFiles, RunResult
from .scenario import Scenario
from .scenario_files import load
from .stepping import Stepper, fixed_statistics
from .system import System, describe, instantiate


def stderr_log(instance: str, status: str, category: str, message: str) -> None:
    print(f"[{instance}] {status} {category}: {message.rstrip()}", file=sys.stderr)


def check_scenario(sc: Scenario) -> System:
    """Load the FMUs, apply parameters, validate connections; no stepping (`flapcosim check`)."""
    system = describe(sc)
    try:
        instantiate(system)
        coupling = Coupling(system)
        for s in system.slaves.values():
            s.enter_initialization_mode()
        coupling.set_initial_inputs(sc.experiment.start)
        for s in system.slaves.values():
            s.exit_initialization_mode()
    finally:
        system.free()
    return system


def _recorder(system: System, coupling: Coupling):
    """A function t -> row of recorded values, prepared once."""
    cols, y_idx, y_pos, others = [], [], [], []
    for k, (inst, v) in enumerate(system.recorded):
        cols.append(f"{inst}.{v.name}")
        if v.type == "Real" and v.causality != "input":
            y_pos.append(k + 1)
            y_idx.append(coupling.y_index[(inst, v.name)])
        else:
            others.append((k + 1, inst, v))
    y_pos, y_idx = np.array(y_pos, int), np.array(y_idx, int)
    n = len(cols) + 1

    readers = [(k, coupling.input_reader(inst, v.name) if v.causality == "input" and v.type == "Real"
                else _value_reader(system.slaves[inst], v)) for k, inst, v in others]
    Y = coupling.Y  # updated in place

    def record(t: float) -> np.ndarray:
        row = np.empty(n)
        row[0] = t
        row[y_pos] = Y[y_idx]
        for k, read in readers:
            row[k] = read(t)
        return row

    return ["time"] + cols, record


def _value_reader(slave, v):
    vrs = [v.vr]
    return lambda t: float(slave.get_values(v.type, vrs)[0])


def run_scenario(sc: Scenario, out_dir: Path | None = None, progress: bool = False,
                 log=None, force: bool = True, reject_every: int = 0, say=None) -> RunResult:
    """Run `sc`; with `out_dir`, write the results as the run goes (results.LiveFiles).

    InputError before any FMU steps: bad input, an output folder that cannot be written, or (with
    force=False, as `flapcosim run` without --force) a run too long or too large for the disk.
    SIGINT/SIGTERM stop the run after the current macro step (status "interrupted"; an adaptive or
    iterated run stops at its next output point).  reject_every: test aid for the adaptive step
    control, see stepping.Stepper.  say(kind, text): called once for each note and warning ("note",
    "warning") as the run learns it (run.json keeps them: `notes`, `warnings`).
    """
    system = describe(sc)  # InputError: nothing has run yet
    sc = system.scenario  # without what a replacing FMU lacks
    exp = sc.experiment
    files = None if out_dir is None else LiveFiles(out_dir)
    if not force:
        refuse_oversized(system, out_dir)
    result = RunResult(sc.name, ["time"], steps_total=None if exp.adaptive else exp.n_steps)
    result.info = {
        "scenario_file": str(sc.file),
        "scenario": sc.resolved,
        "fmus": {inst: {"file": str(m.path), "sha256": m.sha256, "model_identifier": m.identifier,
                        "generation_tool": m.generation_tool} for inst, m in system.models.items()},
        "algorithm": exp.algorithm,
        "extrapolation": exp.extrapolation,
        "step": exp.step,
        "order": system.order,
        "units": {f"{inst}.{v.name}": v.unit for inst, v in system.recorded},  # column -> unit (None: none)
        "notes": system.notes,
        "warnings": system.warnings,  # filled as the coupling finds them (an algebraic loop it breaks)
    }
    if sc.interfaces is not None:
        result.info["interfaces"] = str(sc.interfaces)
    for text in system.notes if say is not None else ():
        say("note", text)
    bar = Progress(exp.n_steps, sc.name, enabled=progress, span=(exp.start, exp.stop))
    wall0 = time.perf_counter()
    t = exp.start
    stepper = None

    def keep(row):
        result.rows.append(row)
        if files is not None:
            files.add(row)

    with stop_on_signals():
        try:
            result.status = "running"
            if files is not None:
                files.running(result)  # before the FMUs load: that alone can take seconds
            instantiate(system, log)
            coupling = Coupling(system)
            for text in system.warnings if say is not None else ():
                say("warning", text)
            result.columns, record = _recorder(system, coupling)
            if files is not None:
                files.start(result)
            coupling.initialize(t)
            keep(record(t))
            every = exp.output_every
            try:
                if exp.adaptive or exp.iterations > 1:
                    stepper = Stepper(coupling, exp, reject_every)

                    def emit(t_out):
                        result.steps_done = stepper.stats.accepted
                        keep(record(t_out))
                        now = time.monotonic()
                        bar.update(round(exp.n_steps * (t_out - exp.start) / (exp.stop - exp.start)), now)
                        if files is not None:
                            files.tick(now)
                        if interrupt.received() is not None:
                            raise _Stop

                    try:
                        stepper.run(emit)
                    except _Stop:
                        pass
                else:
                    for n in range(exp.n_steps):
                        if interrupt.received() is not None:
                            break
                        coupling.macro_step(n)
                        result.steps_done = n + 1
                        if (n + 1) % every == 0 or n + 1 == exp.n_steps:
                            keep(record(exp.start + (n + 1) * exp.step))
                        now = time.monotonic()
                        bar.update(n + 1, now)
                        if files is not None:
                            files.tick(now)
            except Terminated as e:
                coupling.restore_step_start()  # the FMUs that stepped are ahead; the row is at t_n
                result.status, result.message = "terminated", str(e)
                result.info["terminated_by"] = e.instance
            if stepper is not None:
                t, stopped_early = stepper.t, stepper.t < exp.stop - 1e-9 * max(1.0, abs(exp.stop))
            else:
                t = exp.start + result.steps_done * exp.step
                stopped_early = result.steps_done < exp.n_steps
            if interrupt.received() is not None and result.status == "running" and stopped_early:
                sig = interrupt.name(interrupt.received())
                result.status, result.message = "interrupted", f"interrupted by {sig} at t={t:.9g} s"
                result.info["signal"] = sig
            if result.status != "running":
                result.stopped_at = t
                if result.rows[-1][0] != t:  # the last row the output interval did not keep
                    keep(record(t))
            for s in system.slaves.values():
                s.terminate()
            if result.status == "running":
                result.status = "ok"
        except SimulationError as e:
            result.status = "failed"
            result.message = str(e)
            result.failed_at = e.time if e.time is not None else exp.start + result.steps_done * exp.step
        except InputError as e:  # a parameter value the FMU refuses when it is set
            result.status, result.message = "failed", str(e)
            raise
        except OSError as e:  # the results folder became unwritable (a full disk)
            result.status = "failed"
            result.message = f"{files.dir if files else 'results'}: cannot write: {e.strerror or e}"
            result.failed_at = exp.start + result.steps_done * exp.step
        finally:
            if stepper is not None:
                result.steps_done = stepper.stats.accepted
            result.info["step_statistics"] = (stepper.stats.as_dict() if stepper
                                              else fixed_statistics(result.steps_done, exp.step))
            integrators = _integrator_statistics(system)
            if integrators:  # Model Exchange instances: their integrators' steps, events and root findings
                result.info["step_statistics"]["integrators"] = integrators
            bar.close()
            if files is not None:  # the rows' text is part of the run's time (finish reports a failure)
                try:
                    files.flush()
                except OSError:
                    pass
            result.wall_time = time.perf_counter() - wall0
            system.free()
            if files is not None:
                try:
                    files.finish(result)
                except OSError as e:
                    raise InputError(f"{files.dir}: cannot write the results: {e.strerror or e}") from None
    return result


def _integrator_statistics(system: System) -> dict:
    out = {}
    for inst, s in system.slaves.items():
        if system.models[inst].interface == "me":
            try:
                out[inst] = s.statistics()
            except SimulationError:  # its process died: no figures
                pass
    return out


class _Stop(Exception):
    """Raised from an adaptive run's output callback at a signal: the stepper stops there."""


def run_file(path, out_dir=None, overrides=(), stop_time=None, step=None, **kw) -> RunResult:
    return run_scenario(load(path, overrides, stop_time, step), out_dir, **kw)
