"""`flapcosim life FILE.toml`: the wear life of a mission (lifefile.py, wear_life.py, multiscale.py).

DIR (--out, default results/<name>) holds, per mission (DIR itself, or DIR/<id> for each mission
of a [sweep]):
  life.json        status, simulated cycles, every update (cycles; per joint clearance, depths,
                   volume; indices) and the life to each limit; rewritten after every update
  profiles/uNNNN/  the worn profiles the update NNNN simulated on (jointN.csv, wear.py's format)
  runs/            the co-simulations (uNNNN/<phase>, ideal/<phase>)
  figures/         polar profiles, clearance and indices against cycles
  report.md
With a [sweep], DIR/life.json lists the missions and their lives.  --resume continues each mission
from its last update when the life file and the scenarios resolve to the same definition.
The runs of an update go to the local pool (--workers) or to a Dask cluster (--scheduler): the
profiles travel with each run's job as text, its files come back with its row.
"""

from __future__ import annotations

import json
import os
import time
from pathlib import Path

from ..cosim.errors import InputError


def add_arguments(p) -> None:
    p.add_argument("file", help="a life file (scenarios/life/*.toml)")
    p.add_argument("--out", metavar="DIR", help="results folder (default results/<name>)")
    p.add_argument("--set", action="append", metavar="KEY=VALUE",
                   help="override the life file (mission.X, limits.X) or the scenarios (INSTANCE.VARIABLE)")
    p.add_argument("--workers", type=int, metavar="N",
                   help="local worker processes for the runs of one update (default: the number of cores)")
    p.add_argument("--scheduler", metavar="tcp://HOST:PORT",
                   help="run the runs of each update on this Dask cluster (the profiles travel with them)")
    p.add_argument("--resume", action="store_true", help="continue from the last update written in DIR")
    p.add_argument("--quiet", action="store_true", help="no progress, no summary line")


def _write_json(path: Path, data: dict) -> None:
    tmp = path.with_name(f".{path.name}.tmp")
    tmp.write_text(json.dumps(data, indent=1, default=float))
    os.replace(tmp, path)


def _nested(row: dict) -> dict:
    """A flat update {cycles, jointN.field, index} as life.json's {cycles, joints, indices}."""
    from .lifefile import JOINT_FIELDS

    joints, indices = {}, {}
    for k, v in row.items():
        if k == "cycles":
            continue
        head, _, field = k.partition(".")
        if head.startswith("joint") and field in JOINT_FIELDS:
            joints.setdefault(head, {})[field] = v
        else:
            indices[k] = v
    return {"cycles": row["cycles"], "joints": joints, "indices": indices}


def _flat(row: dict) -> dict:
    out = {"cycles": row["cycles"]}
    for joint, fields in row["joints"].items():
        out.update({f"{joint}.{f}": v for f, v in fields.items()})
    out.update(row["indices"])
    return out


class MissionRun:
    """One mission's loop and its files."""

    def __init__(self, mission, out: Path, resume: bool):
        from ..linkage import wear as W
        from .multiscale import History, Loop
        from .wear_life import WearModel

        self.mission, self.out, self.W = mission, out, W
        self.model = WearModel(mission)
        self.digest = mission.digest()
        self.simulated_cycles = 0.0
        self.wall = 0.0
        states = None
        history = History()
        meta = out / "life.json"
        if resume and meta.is_file():
            try:
                old = json.loads(meta.read_text())
            except json.JSONDecodeError:
                old = {}
            if old.get("definition") == self.digest:
                history = History(old["cycles"], [_flat(r) for r in old["updates"]], dict(old["life"]),
                                  old["status"] if old["status"] in ("ok", "limits") else "running")
                self.simulated_cycles = old.get("simulated_cycles", 0.0)
                self.wall = old.get("wall_time_s", 0.0)
                states = self._read_states(len(history.updates))
                if states is None:  # the profiles of that update are not all there: start again
                    history = History()
        if states is None:
            states = self.model.initial_states()
            history = History()
            self.simulated_cycles = 0.0
            self.wall = 0.0
        self.loop = Loop(self.model, states, mission.cycles, dict(mission.limits), history)
        out.mkdir(parents=True, exist_ok=True)
        self.write_states()

    def profile_dir(self, k: int) -> Path:
        return self.out / "profiles" / f"u{k:04d}"

    def _read_states(self, k: int):
        d = self.profile_dir(k)
        states = {}
        try:
            for j in self.model.joints:
                b, jr = self.W.read_profile(d / f"joint{j}.csv", self.model.nodes)
                states[f"joint{j}.bearing"], states[f"joint{j}.journal"] = b, jr
        except ValueError:
            return None
        return states

    def write_states(self) -> None:
        """The profiles the next update simulates on (profiles/uNNNN)."""
        k = len(self.loop.history.updates)
        d = self.profile_dir(k)
        d.mkdir(parents=True, exist_ok=True)
        for j in self.model.joints:
            self.W.write_profile(d / f"joint{j}.csv", self.loop.states[f"joint{j}.bearing"],
                                 self.loop.states[f"joint{j}.journal"],
                                 f"{self.mission.id} joint{j} after {self.loop.history.cycles!r} cycles")

    def jobs(self, ideal_done: set) -> list[dict]:
        k = len(self.loop.history.updates)
        ins = {j: self.profile_dir(k) / f"joint{j}.csv" for j in self.model.joints}
        jobs = []
        for p in self.mission.phases:
            run_dir = self.out / "runs" / f"u{k:04d}" / p.name
            run_dir.mkdir(parents=True, exist_ok=True)
            job = _job(f"{self.mission.id}/u{k:04d}/{p.name}", p.scenario, self.model.phase_data(p), run_dir)
            job["input_files"], job["output_files"] = self.model.profile_files(ins)
            jobs.append(job)
            ideal = self.out / "runs" / "ideal" / p.name
            if str(ideal) not in ideal_done and not _done(ideal):
                jobs.append(_job(f"{self.mission.id}/ideal/{p.name}", p.scenario, self.model.ideal_data(p), ideal))
        return jobs

    def sample(self):
        k = len(self.loop.history.updates)
        runs = [(p, self.out / "runs" / f"u{k:04d}" / p.name, self.out / "runs" / "ideal" / p.name)
                for p in self.mission.phases]
        self.simulated_cycles += sum(p.stop / p.period for p in self.mission.phases)
        return self.model.sample(self.loop.states, runs)

    def write(self, status: str | None = None) -> dict:
        h = self.loop.history
        data = {"name": self.mission.name, "id": self.mission.id, "status": status or h.status,
                "definition": self.digest, "parameters": self.mission.params,
                "simulated_cycles": self.simulated_cycles, "wall_time_s": self.wall,
                "cycles": h.cycles, "mission_cycles": self.mission.cycles,
                "max_increment": self.mission.max_increment,
                "limits": self.mission.limits, "life": h.life,
                "updates": [_nested(r) for r in h.updates]}
        _write_json(self.out / "life.json", data)
        return data


def _done(run_dir: Path) -> bool:
    try:
        return json.loads((run_dir / "run.json").read_text()).get("status") == "ok"
    except (OSError, json.JSONDecodeError):
        return False


def _job(jid: str, scenario: Path, data: dict, out: Path) -> dict:
    return {"id": jid, "file": str(scenario), "data": data, "params": {}, "hash": "", "metrics": [], "out": str(out)}


def run(a) -> int:
    from ..cosim.interrupt import stop_on_signals

    with stop_on_signals():  # before the workers fork: they inherit it
        return _run(a)


def _run(a) -> int:
    from ..cosim import interrupt
    from ..cosim.overrides import parse_set
    from ..cosim.progress import Progress
    from .figures import write_figures
    from .lifefile import load_life
    from .multiscale import advance_all
    from .report import write_report

    if a.workers is not None and a.workers < 1:
        raise InputError(f"--workers: expected a positive number, got {a.workers}")
    if a.workers is not None and a.scheduler:
        raise InputError("--workers applies to local runs; with --scheduler the Dask cluster's workers run them")
    missions = load_life(a.file, parse_set(a.set))
    results_of = _dask_runner(a.scheduler, missions) if a.scheduler else _local_runner(a.workers)
    out = Path(a.out) if a.out else Path("results") / missions[0].name
    try:
        runs = [MissionRun(m, out if len(missions) == 1 else out / m.id, a.resume) for m in missions]
    except ValueError as e:
        raise InputError(str(e)) from None
    by_loop = {id(r.loop): r for r in runs}
    ideal_done: set = set()
    bar = Progress(len(runs), f"life {missions[0].name}", enabled=not a.quiet, delay=0.0)
    failed: list[str] = []

    def simulate(loops):
        t0 = time.perf_counter()
        mr = [by_loop[id(lp)] for lp in loops]
        jobs = [j for r in mr for j in r.jobs(ideal_done)]
        for i, row in results_of(jobs):
            if row.get("status") != "ok":
                failed.append(f"{jobs[i]['id']}: {row.get('message') or row.get('status')}")
            elif "/ideal/" in jobs[i]["id"]:
                ideal_done.add(jobs[i]["out"])
        if interrupt.received() is not None or failed:
            raise _Stop()
        dt = (time.perf_counter() - t0) / max(len(mr), 1)
        samples = []
        for r in mr:
            r.wall += dt
            samples.append(r.sample())
        return samples

    def on_update(lp):
        r = by_loop[id(lp)]
        r.write_states()
        r.write()
        h = lp.history
        done = sum(1 for x in runs if x.loop.done)
        bar.update(done, detail=f"{r.mission.id}: {h.cycles:.4g} of {r.mission.cycles:.4g} cycles, "
                                f"{len(h.updates)} updates")

    status = "ok"
    try:
        advance_all([r.loop for r in runs], simulate, on_update)
    except _Stop:
        status = "interrupted" if interrupt.received() is not None else "failed"
    except ValueError as e:  # a run's outputs cannot give the indices, the extrapolation stalls
        failed.append(str(e))
        status = "failed"
    bar.close()
    results = []
    for r in runs:
        data = r.write(None if status == "ok" else status)
        write_figures(r.out, data)
        write_report(r.out, data, r.mission, failed)
        results.append(data)
    if len(runs) > 1:
        _write_json(out / "life.json", {"name": missions[0].name, "status": status,
                                        "missions": {d["id"]: {"parameters": d["parameters"], "status": d["status"],
                                                               "life": d["life"], "cycles": d["cycles"],
                                                               "simulated_cycles": d["simulated_cycles"]}
                                                     for d in results}})
    if not a.quiet:
        for d in results:
            life = ", ".join(f"{k} {v:.4g}" if v is not None else f"{k} not reached" for k, v in d["life"].items())
            print(f"{d['id']}: {d['status']}, {d['cycles']:.4g} cycles in {len(d['updates'])} updates "
                  f"({d['simulated_cycles']:.4g} simulated, {d['wall_time_s']:.1f} s)"
                  f"{'; life: ' + life if life else ''}; results in {out}")
    for f in failed:
        print(f"flapcosim life: {f}")
    return 0 if status == "ok" else (130 if status == "interrupted" else 1)


def _local_runner(workers: int | None):
    """The runs of an update on the local pool: an iterator of (index, row) per list of jobs."""
    from ..sweeps.points import make_row, run_point
    from ..sweeps.pool import JobFailed, run_jobs

    def results(jobs):
        for i, row in run_jobs(run_point, jobs, workers, in_process=False):
            yield i, make_row(jobs[i], {}, "failed", str(row), None) if isinstance(row, JobFailed) else row

    return results


def _dask_runner(address: str, missions):
    """The runs of an update on the Dask cluster at `address` (sweeps.dask_cluster: each run a task, the
    FMUs scattered to the workers, a run's files back with its row)."""
    from ..cosim.scenario import check
    from ..cosim.system import describe
    from ..sweeps.dask_cluster import _reachable, run_dask

    _reachable(address)
    fmu_files: dict = {}
    for m in missions[:1]:  # a [sweep] changes parameters, not FMUs
        for p in m.phases:
            for inst, info in describe(check(p.data, p.scenario)).models.items():
                if fmu_files.setdefault(inst, (str(info.path), info.sha256))[1] != info.sha256:
                    raise InputError(f"{m.file}: --scheduler: the phases use different FMUs under the instance "
                                     f"'{inst}'; give them instances of their own")
    return lambda jobs: run_dask(address, jobs, fmu_files)


class _Stop(Exception):
    """A run of the update failed or a signal came: stop with what is written."""
