"""The default system in libcosim: where the time of a run goes, stepping and whole process apart.

    python benchmarks/bench_libcosim.py [--steps 5000] [--repeat 3] [--switch-interval S]
                                        [--ema EMA.fmu --linkage Linkage.fmu]

The system is EMA.fmu and Linkage.fmu with their defaults, a constant 2 mm position command,
Jacobi (libcosim's fixed-step algorithm), 1e-4 s.  Each configuration runs in a fresh process:
- `run_libcosim.py`: tests/interop/run_libcosim.py as the interop tests run it (its six
  observer reads per step included), timed as a whole process;
- `api`, `api, no reads`: the same through libcosimpy's API, with and without those reads,
  each phase timed: import, instantiation of each FMU (libpython's packages, numba), the first
  step (initialisation: the kernels from the cache), then the stepping;
- `ssp, N worker threads`: the system exported as an SSP package (`flapcosim export-ssp`) whose
  osp:FixedStepAlgorithm sets libcosim's numWorkerThreads (default: one less than the cores).
Wall and CPU time (process_time: every thread of the process) are printed for each phase: on a
shared machine the CPU time is the steadier figure.  RTF = simulated time / time.  --ema and
--linkage run other builds of the FMUs (an older revision's, from $FLAPCOSIM_CACHE/fmus) instead
of this tree's, in every configuration.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
import zipfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
H = 1e-4
COMMAND = 0.002
CONNECTIONS = [["ema.nut_velocity", "linkage.nut_velocity"], ["linkage.rod_position", "ema.rod_position"],
               ["linkage.rod_force", "ema.rod_force"]]
RECORD = ["ema.nut_velocity", "ema.nut_position", "ema.motor_speed", "ema.i_q", "linkage.rod_position",
          "linkage.rod_force"]  # what the interop tests record
SCENARIO = f"""name = "default_system"
[experiment]
stop = 1.0
step = {H!r}
algorithm = "jacobi"
[fmus.ema]
fmu = "EMA"
[fmus.linkage]
fmu = "Linkage"
""" + "".join(f'[[connections]]\nfrom = "{a}"\nto = "{b}"\n' for a, b in CONNECTIONS) + f"""
[inputs."ema.position_command"]
signal = "constant"
value = {COMMAND!r}
"""


def child(spec: dict) -> dict:
    """Run in this process; return each phase's (wall, cpu) seconds."""
    phases = {}
    clock = [time.perf_counter(), time.process_time()]

    def lap(name):
        w, c = time.perf_counter(), time.process_time()
        phases[name] = (w - clock[0], c - clock[1])
        clock[:] = [w, c]

    if spec.get("switch_interval"):
        sys.setswitchinterval(spec["switch_interval"])
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy.CosimSlave import CosimLocalSlave

    lap("import libcosimpy")
    reads = []
    if "ssp" in spec:
        ex = CosimExecution.from_ssp_file(ssp_path=spec["ssp"])
        lap("load the SSP package (both FMUs instantiated)")
    else:
        ex = CosimExecution.from_step_size(step_size=int(round(H * 1e9)))
        for inst in ("ema", "linkage"):
            ex.add_local_slave(CosimLocalSlave(fmu_path=spec["fmus"][inst], instance_name=inst))
            lap(f"instantiate {inst}")
        refs = {}
        for inst in ("ema", "linkage"):
            i = ex.slave_index_from_instance_name(inst)
            refs.update({f"{inst}.{v.name.decode()}": (i, v.reference) for v in ex.slave_variables(i)})
        ex.real_initial_value(*refs["ema.position_command"], COMMAND)
        for a, b in CONNECTIONS:
            ex.connect_real_variables(*refs[a], *refs[b])
        obs = CosimObserver.create_last_value()
        ex.add_observer(obs)
        reads = [refs[n] for n in RECORD] if spec["reads"] else []
    ex.step()
    lap("first step (initialisation)")
    for _ in range(spec["steps"] - 1):
        ex.step()
        for i, vr in reads:
            obs.last_real_values(i, [vr])
    lap("stepping")
    phases["threads"] = len(os.listdir(f"/proc/{os.getpid()}/task"))
    return phases


def run(cmd: list[str], cwd=None) -> tuple[float, str]:
    t0 = time.perf_counter()
    p = subprocess.run(cmd, capture_output=True, text=True, cwd=cwd)
    wall = time.perf_counter() - t0
    if p.returncode != 0:
        raise SystemExit(f"bench_libcosim: {' '.join(cmd[:3])} failed: {(p.stderr.strip().splitlines() or ['?'])[-1]}")
    return wall, p.stdout


def ssp_with(src: Path, dst: Path, threads: int | None, fmus: dict) -> Path:
    """A copy of the SSP package with numWorkerThreads on its osp:FixedStepAlgorithm (unless None)
    and these FMU files (instance -> path) in resources/."""
    files = {f"resources/{Path(p).name}": p for p in fmus.values()}
    with zipfile.ZipFile(src) as zin, zipfile.ZipFile(dst, "w", zipfile.ZIP_DEFLATED) as zout:
        for item in zin.infolist():
            data = Path(files[item.filename]).read_bytes() if item.filename in files else zin.read(item.filename)
            if item.filename == "SystemStructure.ssd" and threads is not None:
                text = data.decode()
                tag = "<osp:FixedStepAlgorithm "
                assert tag in text, "no osp:FixedStepAlgorithm in the export"
                data = text.replace(tag, f'{tag}numWorkerThreads="{threads}" ').encode()
            zout.writestr(item, data)
    return dst


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--steps", type=int, default=5000, help="communication steps (default 5000 = 0.5 s)")
    ap.add_argument("--repeat", type=int, default=3, help="runs per configuration (the best is printed)")
    ap.add_argument("--switch-interval", type=float, help="sys.setswitchinterval in every run (default: Python's 5 ms)")
    ap.add_argument("--ema", help="EMA.fmu to run (default: this tree's build)")
    ap.add_argument("--linkage", help="Linkage.fmu to run (default: this tree's build)")
    ap.add_argument("--child", help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.child:
        print(json.dumps(child(json.loads(a.child))))
        sys.stdout.flush()
        os._exit(0)  # libcosim's and pythonfmu's teardown can crash after the work is done

    sys.path.insert(0, str(HERE))
    from reference_loop import print_reference_loop

    from flapcosim.fmutools import project_fmus

    print_reference_loop()
    fmus = {"ema": a.ema or str(project_fmus.ensure("EMA")), "linkage": a.linkage or str(project_fmus.ensure("Linkage"))}
    print(f"FMUs: {fmus['ema']}, {fmus['linkage']}")
    sim = a.steps * H
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        (tmp / "default_system.toml").write_text(SCENARIO)
        run([sys.executable, "-m", "flapcosim", "export-ssp", str(tmp / "default_system.toml"),
             "--out", str(tmp / "default.ssp")])
        spec = {"step": H, "steps": a.steps, "fmus": fmus, "connections": CONNECTIONS,
                "initial": {"ema.position_command": COMMAND}, "record": RECORD}
        (tmp / "spec.json").write_text(json.dumps(spec))
        configs = [("api", {"fmus": fmus, "reads": True}), ("api, no reads", {"fmus": fmus, "reads": False})]
        for n in (None, 1, 0):
            ssp = ssp_with(tmp / "default.ssp", tmp / f"w{n}.ssp", n, fmus)
            configs.append((f"ssp, {'default' if n is None else n} worker threads", {"ssp": str(ssp)}))
        best: dict[str, tuple] = {}
        for _ in range(max(1, a.repeat)):
            wall, _out = run([sys.executable, str(ROOT / "tests" / "interop" / "run_libcosim.py"),
                              str(tmp / "spec.json"), str(tmp / "out.json")])
            if "run_libcosim.py" not in best or wall < best["run_libcosim.py"][0]:
                best["run_libcosim.py"] = (wall, None)
            for name, extra in configs:
                child_spec = {"steps": a.steps, "switch_interval": a.switch_interval, **extra}
                wall, out = run([sys.executable, __file__, "--child", json.dumps(child_spec)])
                phases = json.loads(out.strip().splitlines()[-1])
                if name not in best or phases["stepping"][1] < best[name][1]["stepping"][1]:
                    best[name] = (wall, phases)
    print(f"{sim:g} s simulated ({a.steps} steps of {H:g} s), best of {a.repeat} by stepping CPU time")
    print(f"  run_libcosim.py: whole process {best['run_libcosim.py'][0]:.2f} s wall, "
          f"RTF {sim / best['run_libcosim.py'][0]:.2f}")
    for name, _ in configs:
        wall, phases = best[name]
        threads = phases.pop("threads")
        w, c = phases["stepping"]
        print(f"  {name}: whole process {wall:.2f} s wall (RTF {sim / wall:.2f}), {threads} threads; stepping "
              f"{w:.3f} s wall (RTF {sim / w:.2f}), {c:.3f} s CPU (RTF {sim / c:.2f}, "
              f"{1e6 * c / (a.steps - 1):.0f} µs per step)")
        print("      " + "; ".join(f"{k} {v[0]:.2f}/{v[1]:.2f} s" for k, v in phases.items() if k != "stepping")
              + " (wall/CPU)")
    print_reference_loop()


if __name__ == "__main__":
    main()
