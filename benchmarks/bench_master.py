"""The master's own cost per communication step, next to a plain hand-written fmpy loop.

Both drive the same two demo FMUs (the two halves of the linear oscillator),
Jacobi with hold, three connections, the same number of steps.  The plain loop
is what one would write by hand with fmpy's FMU2Slave: setReal, doStep, getReal.
The difference between the two is the master's overhead (exchange bookkeeping,
non-finite check, recording).

Ecos (ecospy, a C++ master) runs the same two FMUs with the same connections in a child
process (its teardown can crash): its time is sim.step over all the steps, after init.

    python benchmarks/bench_master.py [--steps N]
"""

import argparse
import json
import subprocess
import sys
import time
from pathlib import Path

from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

from flapcosim.fmutools import project_fmus
from flapcosim.cosim.runner import run_scenario
from flapcosim.cosim.scenario_files import load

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


ECOS = """
import json, os, sys, time
from ecospy import EcosSimulation, EcosSimulationStructure
mass, coup, n, h = sys.argv[1], sys.argv[2], int(sys.argv[3]), float(sys.argv[4])
ss = EcosSimulationStructure()
ss.add_model("mass", mass)
ss.add_model("coupling", coup)
for src, dst in (("mass::x", "coupling::x1"), ("mass::v", "coupling::v1"), ("coupling::force", "mass::force")):
    ss.make_real_connection(src, dst)
sim = EcosSimulation(step_size=h, structure=ss)
assert sim.init(0.0)
t0 = time.perf_counter()
sim.step(n)
print(json.dumps({"wall": time.perf_counter() - t0}))
sys.stdout.flush()
os._exit(0)
"""


def ecos(mass_path, coupling_path, n, h):
    """Seconds for n steps in Ecos, or None when ecospy cannot run here."""
    p = subprocess.run([sys.executable, "-c", ECOS, str(mass_path), str(coupling_path), str(n), repr(h)],
                       capture_output=True, text=True)
    lines = [ln for ln in p.stdout.splitlines() if ln.startswith("{")]
    if p.returncode != 0 or not lines:
        print(f"Ecos did not run: {(p.stderr.strip().splitlines() or ['?'])[-1]}")
        return None
    return json.loads(lines[-1])["wall"]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--steps", type=int, default=20000)
    a = ap.parse_args()
    h = 1e-3
    mass, coup = project_fmus.ensure("OscillatorMass"), project_fmus.ensure("OscillatorCoupling")
    sc = load(HERE.parent / "scenarios" / "demo" / "two_mass.toml",
              [("experiment.algorithm", "jacobi"), ("experiment.extrapolation", 0),
               ("experiment.stop", a.steps * h), ("experiment.step", h), ("experiment.output_interval", h)])
    sys.path.insert(0, str(HERE))
    from reference_loop import print_reference_loop

    print_reference_loop()
    best_master, best_plain, best_ecos = float("inf"), float("inf"), float("inf")
    for _ in range(3):  # alternating, so that all three see the same machine
        r = run_scenario(sc)
        assert r.ok, r.message
        best_master = min(best_master, r.wall_time)
        best_plain = min(best_plain, plain_fmpy(mass, coup, a.steps, h))
        e = ecos(mass, coup, a.steps, h)
        best_ecos = min(best_ecos, e if e is not None else float("inf"))
    us_m, us_p = 1e6 * best_master / a.steps, 1e6 * best_plain / a.steps
    print(f"steps: {a.steps} (best of 3)")
    print(f"flapcosim master : {us_m:7.1f} us/step (incl. instantiate, init, recording every step)")
    print(f"plain fmpy loop  : {us_p:7.1f} us/step")
    print(f"ratio master/plain: {us_m / us_p:.2f}")
    if best_ecos < float("inf"):
        us_e = 1e6 * best_ecos / a.steps
        print(f"Ecos (ecospy)    : {us_e:7.1f} us/step (stepping only, no recording)")
        print(f"ratio flapcosim/Ecos: {us_m / us_e:.2f}")


if __name__ == "__main__":
    main()
