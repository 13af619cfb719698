"""Speed of the paper's cases: wall time, real-time factor, where the time goes.

    python benchmarks/bench_paper.py [--cases a,b] [--stop-time T] [--repeat N] [--against REV]
                                     [--set KEY=VALUE ...] [--new-set KEY=VALUE ...]

Each case runs in a fresh process, as `flapcosim run` would.  Per case it prints the simulated
time; the whole-process wall time and its start-up part (interpreter, imports, scenario and
FMU files: everything before the run's clock starts); the run's wall time as run.json records it
(instantiation, stepping, writing) and the real-time factor RTF = simulated time / that wall
time; within it, the FMUs' loading (instantiation and initialisation, where their Python
packages and compiled kernels load) and then the shares of the rest spent inside each FMU's
calls and in the master (the rest: exchange, recording, writing); and, for each FMU that
reports them (the `solver.*` local variables), internal steps, rejected steps, contact onsets
and right-hand-side evaluations per simulated second.

--against REV checks REV out into a temporary worktree with its own virtual environment and
runs the same cases there, alternating old and new, best of --repeat; it prints the speed-up
per case.  Every figure is of this machine only: the reference loop's time is printed first.

--set applies scenario overrides (INSTANCE.VARIABLE=VALUE, as `flapcosim run --set`) to every case
on both sides; --new-set to the new side only, and without --against the old side is then this
checkout without them (the cost of a model option, e.g. wear, side by side).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
COUNTERS = ("solver.steps", "solver.rejected", "solver.onsets", "solver.evaluations", "solver.stiff_steps")
DEFAULT_CASES = "s54_ema_ideal,s54_ema_j1,s54_ema_j1234,table4_2hz,table5_1hz,s55_ema_j1_flexible"


def child(case_file: str, stop_time: float | None, sets: list[str]) -> dict:
    """Run one case in this process with timers around every FMU call; returns the figures."""
    t_import = time.perf_counter()
    try:  # the package's layout since issue 16; --against an older revision runs this in its flat one
        from flapcosim.cosim.runner import run_scenario
        from flapcosim.cosim.scenario_files import load
        try:  # the slaves' sub-package since issue 22
            from flapcosim.cosim.slaves import fmi2 as fmi
        except ImportError:
            from flapcosim.cosim import fmi
    except ImportError:
        from flapcosim import fmi
        from flapcosim.runner import run_scenario
        from flapcosim.scenario import load

    inside: dict[str, float] = {}  # instance -> time inside its calls while stepping
    loading: dict[str, float] = {}  # instance -> time to instantiate and initialise it
    counters: dict[str, dict] = {}

    def timed(fn, who, into):
        def wrapper(self, *a, **k):
            t0 = time.perf_counter()
            try:
                return fn(self, *a, **k)
            finally:
                name = who(self, *a)
                into[name] = into.get(name, 0.0) + time.perf_counter() - t0
        return wrapper

    def read_counters(fn):
        def wrapper(self, *a, **k):
            have = [n for n in COUNTERS if n in self.info.variables]
            if have:
                vrs = [self.info.variables[n].vr for n in have]
                counters[self.name] = dict(zip(have, self.get_values("Integer", vrs)))
            return fn(self, *a, **k)
        return wrapper

    by_slave, by_port = (lambda s, *a: s.name), (lambda p, *a: p.slave.name)
    for cls, names, who, into in (
            (fmi.Slave, ("do_step", "get_values", "set_value"), by_slave, inside),
            (fmi.RealPort, ("read", "write"), by_port, inside),
            (fmi.Slave, ("setup_experiment", "enter_initialization_mode", "exit_initialization_mode"),
             by_slave, loading)):
        for n in names:
            setattr(cls, n, timed(getattr(cls, n), who, into))
    fmi.Slave.__init__ = timed(fmi.Slave.__init__, lambda s, name, *a: name, loading)
    fmi.Slave.terminate = read_counters(fmi.Slave.terminate)

    from flapcosim.cosim.overrides import parse_set

    sc = load(case_file, parse_set(sets), stop_time, None)
    with tempfile.TemporaryDirectory() as out:
        t_run = time.perf_counter()
        r = run_scenario(sc, Path(out))
        t_end = time.perf_counter()
        run_json = json.loads((Path(out) / "run.json").read_text())
    sim = r.simulated_time()
    return {
        "status": r.status, "message": r.message, "simulated": sim,
        "startup_in_process": t_run - t_import, "run_wall": run_json["wall_time_s"],
        "after_run": time.perf_counter() - t_end, "inside": inside, "loading": loading, "counters": counters,
    }


def run_child(python: str, script: Path, case_file: Path, stop_time: float | None, cwd: Path,
              sets: list[str] = ()) -> dict:
    cmd = [python, str(script), "--child", str(case_file)] + [f"--set={s}" for s in sets]
    if stop_time is not None:
        cmd += ["--stop-time", repr(stop_time)]
    t0 = time.perf_counter()
    p = subprocess.run(cmd, capture_output=True, text=True, cwd=cwd)
    wall = time.perf_counter() - t0
    lines = [ln for ln in p.stdout.splitlines() if ln.startswith("{")]
    if p.returncode != 0 or not lines:
        tail = (p.stderr.strip().splitlines() or ["(no output)"])[-1]
        raise SystemExit(f"bench_paper: {case_file.name} failed in {python}: {tail}")
    d = json.loads(lines[-1])
    d["process_wall"] = wall
    # start-up: everything in the process before the run's clock starts
    d["startup"] = wall - d["run_wall"] - d["after_run"]
    return d


def setup_against(rev: str, base: Path) -> tuple[str, Path]:
    """A worktree of REV with its own venv; returns (python, its bench script or ours)."""
    wt = base / "worktree"
    subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "--detach", str(wt), rev],
                   check=True, capture_output=True)
    venv = base / "venv"
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True)
    py = str(venv / "bin" / "python")
    p = subprocess.run([py, "-m", "pip", "install", "-q", "-e", str(wt)], capture_output=True, text=True)
    if p.returncode != 0:
        raise SystemExit(f"bench_paper: installing {rev} failed: {p.stderr.strip().splitlines()[-1:]}")
    return py, wt


def fmt_row(name, d):
    sim, run = d["simulated"], d["run_wall"]
    load = sum(d["loading"].values())
    rest = run - load  # stepping, recording and writing
    shares = {k: v / rest for k, v in d["inside"].items()}
    master = 1.0 - sum(shares.values())
    share_txt = " ".join(f"{k} {100 * v:4.1f}%" for k, v in sorted(shares.items()))
    return (f"{name:24s} {sim:5.2f} s sim | process {d['process_wall']:6.2f} s, start-up {d['startup']:4.2f} s"
            f" | run {run:6.2f} s, RTF {sim / run:5.2f}: FMU loading {load:4.2f} s, then "
            f"master {100 * master:4.1f}% {share_txt}")


def fmt_counters(d):
    sim = d["simulated"]
    out = []
    for inst, c in sorted(d["counters"].items()):
        per = ", ".join(f"{k.split('.')[1]} {v / sim:,.0f}" for k, v in c.items())
        out.append(f"{'':24s}   {inst} per simulated s: {per}")
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--cases", default=DEFAULT_CASES, help="comma-separated case names, or 'all'")
    ap.add_argument("--stop-time", type=float, default=None, help="override every case's stop time")
    ap.add_argument("--repeat", type=int, default=1, help="runs per case (best is reported)")
    ap.add_argument("--against", metavar="REV", help="also run REV (a git revision) side by side")
    ap.add_argument("--json", metavar="FILE", help="write every figure to FILE")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="override, both sides")
    ap.add_argument("--new-set", action="append", default=[], metavar="KEY=VALUE",
                    help="override, the new side only (without --against: the old side is this checkout)")
    ap.add_argument("--child", metavar="CASE_FILE", help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.child:
        print(json.dumps(child(a.child, a.stop_time, a.set)))
        return

    sys.path.insert(0, str(HERE))
    from reference_loop import print_reference_loop

    print_reference_loop()
    from flapcosim.paper.cases import case_path, list_cases

    names = list_cases() if a.cases == "all" else [c.strip() for c in a.cases.split(",") if c.strip()]
    sides = [("new", sys.executable, ROOT, a.set + a.new_set)]
    with tempfile.TemporaryDirectory() as tmp:
        if a.against:
            print(f"setting up {a.against} in a temporary worktree and venv ...", flush=True)
            py, wt = setup_against(a.against, Path(tmp))
            sides.insert(0, ("old", py, wt, a.set))
        elif a.new_set:
            sides.insert(0, ("old", sys.executable, ROOT, a.set))
        results: dict[str, dict] = {}
        try:
            for name in names:
                best: dict[str, dict] = {}
                walls: dict[str, list] = {}
                for _ in range(max(1, a.repeat)):
                    for side, py, root, sets in sides:  # alternate old and new: both see the same machine
                        case_file = case_path(name, root / "scenarios" / "paper")
                        d = run_child(py, HERE / "bench_paper.py", case_file, a.stop_time, root, sets)
                        walls.setdefault(side, []).append(d["run_wall"])
                        if side not in best or d["run_wall"] < best[side]["run_wall"]:
                            best[side] = d
                results[name] = best
                for side, *_ in sides:
                    label = name if len(sides) == 1 else f"{name} [{side}]"
                    print(fmt_row(label, best[side]))
                    for line in fmt_counters(best[side]):
                        print(line)
                if len(sides) > 1:
                    o, n = best["old"], best["new"]
                    ratios = sorted(x / y for x, y in zip(walls["old"], walls["new"]))  # of the runs side by side
                    print(f"{'':24s}   speed-up run {o['run_wall'] / n['run_wall']:.2f}x (median of the "
                          f"{len(ratios)} pairs {ratios[len(ratios) // 2]:.2f}x), "
                          f"whole process {o['process_wall'] / n['process_wall']:.2f}x", flush=True)
        finally:
            if a.against:
                subprocess.run(["git", "-C", str(ROOT), "worktree", "remove", "--force", str(Path(tmp) / "worktree")],
                               capture_output=True)
    if a.json:
        Path(a.json).write_text(json.dumps(results, indent=1))
    total = {side: sum(r[side]["run_wall"] for r in results.values()) for side, *_ in sides}
    sim = sum(r["new"]["simulated"] for r in results.values())
    print(f"total: {sim:.2f} s simulated, run wall " + ", ".join(f"{k} {v:.2f} s" for k, v in total.items()))


if __name__ == "__main__":
    os.environ.setdefault("PYTHONHASHSEED", "0")
    main()
