"""The master's own cost per communication step, next to a plain hand-written fmpy loop.

Both drive the same two demo FMUs (the two halves of the linear oscillator),
Jacobi with hold, three connections, the same number of steps.  The plain loop
is what one would write by hand with fmpy's FMU2Slave: setReal, doStep, getReal.
The difference between the two is the master's overhead (exchange bookkeeping,
non-finite check, recording).

    python benchmarks/bench_master.py [--steps N]
"""

import argparse
import time
from pathlib import Path

from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

from flapcosim import project_fmus
from flapcosim.runner import run_scenario
from flapcosim.scenario import load

HERE = Path(__file__).resolve().parent


def plain_fmpy(mass_path, coupling_path, n, h):
    fmus, vrs = [], []
    for path, name in ((mass_path, "mass"), (coupling_path, "coupling")):
        md = read_model_description(str(path))
        f = FMU2Slave(guid=md.guid, unzipDirectory=extract(str(path)),
                      modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
        f.instantiate()
        f.setupExperiment(startTime=0.0)
        f.enterInitializationMode()
        f.exitInitializationMode()
        fmus.append(f)
        vrs.append({v.name: v.valueReference for v in md.modelVariables})
    mass, coup = fmus
    mv, cv = vrs
    x_vr, f_vr = [mv["x"], mv["v"]], [cv["force"]]
    x1_vr, force_vr = [cv["x1"], cv["v1"]], [mv["force"]]
    t0 = time.perf_counter()
    xv = mass.getReal(x_vr)
    coup.setReal(x1_vr, xv)
    force = coup.getReal(f_vr)
    for k in range(n):
        t = k * h
        mass.setReal(force_vr, force)
        coup.setReal(x1_vr, xv)
        mass.doStep(t, h)
        coup.doStep(t, h)
        xv = mass.getReal(x_vr)
        coup.setReal(x1_vr, xv)  # feed-through: the force of the new instant
        force = coup.getReal(f_vr)
    wall = time.perf_counter() - t0
    for f in fmus:
        f.terminate()
        f.fmi2FreeInstance(f.component)
    return wall


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--steps", type=int, default=20000)
    a = ap.parse_args()
    h = 1e-3
    mass, coup = project_fmus.ensure("OscillatorMass"), project_fmus.ensure("OscillatorCoupling")
    sc = load(HERE.parent / "scenarios" / "demo" / "two_mass.toml",
              [("experiment.algorithm", "jacobi"), ("experiment.extrapolation", 0),
               ("experiment.stop", a.steps * h), ("experiment.step", h), ("experiment.output_interval", h)])
    best_master, best_plain = float("inf"), float("inf")
    for _ in range(3):
        r = run_scenario(sc)
        assert r.ok, r.message
        best_master = min(best_master, r.wall_time)
        best_plain = min(best_plain, plain_fmpy(mass, coup, a.steps, h))
    us_m, us_p = 1e6 * best_master / a.steps, 1e6 * best_plain / a.steps
    print(f"steps: {a.steps} (best of 3)")
    print(f"flapcosim master : {us_m:7.1f} us/step (incl. instantiate, init, recording every step)")
    print(f"plain fmpy loop  : {us_p:7.1f} us/step")
    print(f"ratio master/plain: {us_m / us_p:.2f}")


if __name__ == "__main__":
    main()
