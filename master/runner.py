"""Run a scenario: build the system, initialise, step, record, write the results.

`run_scenario` is what `flapcosim run` calls and what other code (reports,
sweeps, tests) uses.  Bad input raises InputError before any FMU steps; a
failure during the run is caught, the rows computed so far are kept, and the
result says where and why it stopped.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

from .algorithm import Coupling
from .errors import SimulationError
from .progress import Progress
from .results import RunResult, write
from .scenario import Scenario, load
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

    def record(t: float) -> np.ndarray:
        row = np.empty(n)
        row[0] = t
        row[y_pos] = coupling.Y[y_idx]
        for k, inst, v in others:
            if v.causality == "input" and v.type == "Real":
                row[k] = coupling.input_value(inst, v.name, t)
            else:
                row[k] = float(system.slaves[inst].get_values(v.type, [v.vr])[0])
        return row

    return ["time"] + cols, record


def run_scenario(sc: Scenario, out_dir: Path | None = None, progress: bool = False,
                 log=None, reject_every: int = 0) -> RunResult:
    """reject_every: test aid for the adaptive step control, see stepping.Stepper."""
    system = describe(sc)  # InputError: nothing has run yet
    exp = sc.experiment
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
    }
    bar = Progress(exp.n_steps, sc.name, enabled=progress)
    wall0 = time.perf_counter()
    t = exp.start
    stepper = None
    try:
        instantiate(system, log)
        coupling = Coupling(system)
        result.columns, record = _recorder(system, coupling)
        for s in system.slaves.values():
            s.enter_initialization_mode()
        # connected outputs reach inputs before the first step, as libcosim, OMSimulator, PyFMI and Ecos do
        coupling.exchange(t)
        coupling.set_initial_inputs(t)
        coupling.exchange(t)
        for s in system.slaves.values():
            s.exit_initialization_mode()
        coupling.exchange(t)  # outputs may change when the FMUs leave initialisation
        result.rows.append(record(t))
        every = exp.output_every
        if exp.adaptive or exp.iterations > 1:
            stepper = Stepper(coupling, exp, reject_every)

            def emit(t):
                result.steps_done = stepper.stats.accepted
                result.rows.append(record(t))
                bar.update(round(exp.n_steps * (t - exp.start) / (exp.stop - exp.start)), f"t={t:.4g} s")

            stepper.run(emit)
        else:
            for n in range(exp.n_steps):
                coupling.macro_step(n)
                result.steps_done = n + 1
                if (n + 1) % every == 0 or n + 1 == exp.n_steps:
                    t = exp.start + (n + 1) * exp.step
                    result.rows.append(record(t))
                    bar.update(n + 1, f"t={t:.4g} s")
        for s in system.slaves.values():
            s.terminate()
    except SimulationError as e:
        result.status = "failed"
        result.message = str(e)
        result.failed_at = e.time if e.time is not None else exp.start + result.steps_done * exp.step
    finally:
        if stepper is not None:
            result.steps_done = stepper.stats.accepted
        result.info["step_statistics"] = (stepper.stats.as_dict() if stepper
                                          else fixed_statistics(result.steps_done, exp.step))
        bar.close()
        result.wall_time = time.perf_counter() - wall0
        system.free()
        if out_dir is not None:
            write(result, out_dir)
    return result


def run_file(path, out_dir=None, overrides=(), stop_time=None, step=None, **kw) -> RunResult:
    return run_scenario(load(path, overrides, stop_time, step), out_dir, **kw)

