"""The wear life of a mission: the worn profiles as the slow states of the multi-scale loop.

Each update simulates every phase on the current profiles (the Linkage FMU starts from them,
`jointN.wear.profile_file`, counts wear over the run's last cycles, `wear.start_time`, and writes
the profiles it ends with, `jointN.wear.profile_output`).  The profiles travel with the run's job
as text, and come back in its folder, so that a Dask worker needs no shared filesystem.  The rate
per mission cycle of each profile is the share-weighted sum over the phases of (end - start) /
counted cycles.  The extrapolation lets no joint's clearance grow by more than max_increment of
itself: the clearance of a joint is c0 + max w_b + max w_j (the deepest points of bearing and
journal aligned), and its rate is bounded by max rate_b + max rate_j.

The indices compare each run with the phase's ideal run (every joint without clearance), over the
same counted cycles: omega_error, the peak shaft speed's error [%] (Tables 6-7); alpha_rms, the RMS
index of the sampled shaft acceleration [%]; angle_error, the largest shaft-angle error [deg].
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from ..linkage import wear as W
from ..linkage.parameters import DEFAULTS
from ..sweeps import metrics
from ..sweeps.points import read_timeseries
from .lifefile import Mission, Phase
from .multiscale import Sample, increment_limited

ALPHA_INTERVAL = 1e-3  # s: the sampled acceleration of the indices (as the paper report's)
DEG = 180.0 / math.pi


def _param(mission: Mission, phase: Phase, name: str):
    pars = (phase.data["fmus"][mission.instance].get("parameters") or {})
    return pars.get(name, DEFAULTS[name])


class WearModel:
    """The multiscale.Model of one mission's joints."""

    def __init__(self, mission: Mission):
        self.mission = mission
        ph = mission.phases[0]
        self.joints = [j for j in range(1, 5)
                       if any(bool(_param(mission, p, f"joint{j}.wear.enabled")) for p in mission.phases)]
        if not self.joints:
            raise ValueError(f"{mission.file}: no joint has wear (set \"{mission.instance}.jointN.wear.enabled\" = true "
                             "in [wear])")
        self.c0 = {}
        for j in self.joints:
            c0 = float(_param(mission, ph, f"joint{j}.clearance"))
            if c0 <= 0.0:
                raise ValueError(f"{mission.file}: joint{j} has wear but no clearance in {ph.scenario.name}")
            self.c0[j] = c0
        self.nodes = int(_param(mission, ph, "wear.nodes"))
        self.rb = float(_param(mission, ph, "contact.bearing_radius"))
        self.length = float(_param(mission, ph, "contact.bearing_length"))

    def initial_states(self) -> dict[str, np.ndarray]:
        """Zero, or the profile files the scenario or [wear] starts from."""
        states = {}
        for j in self.joints:
            path = str(_param(self.mission, self.mission.phases[0], f"joint{j}.wear.profile_file"))
            b, jr = (W.read_profile(path, self.nodes, f"joint{j}.wear.profile_file") if path
                     else (np.zeros(self.nodes), np.zeros(self.nodes)))
            states[f"joint{j}.bearing"], states[f"joint{j}.journal"] = b, jr
        return states

    # --- the runs of one update ---------------------------------------------------------------
    def phase_data(self, phase: Phase) -> dict:
        """The phase's scenario counting wear over its last cycles (the profiles: `profile_files`)."""
        import copy

        data = copy.deepcopy(phase.data)
        pars = data["fmus"][self.mission.instance].setdefault("parameters", {})
        pars["wear.start_time"] = phase.stop - phase.cycles * phase.period
        return data

    def profile_files(self, profiles_in: dict[int, Path]) -> tuple[dict, dict]:
        """A run's input_files and output_files (sweeps.points.run_point): the profiles it starts from
        travel as text with the job, those it ends with come back in its folder (jointN.csv)."""
        inst = self.mission.instance
        ins = {f"{inst}.joint{j}.wear.profile_file": {"name": f"joint{j}.csv", "text": profiles_in[j].read_text(),
                                                       "source": str(profiles_in[j])} for j in self.joints}
        outs = {f"{inst}.joint{j}.wear.profile_output": f"joint{j}.csv" for j in self.joints}
        return ins, outs

    def ideal_data(self, phase: Phase) -> dict:
        import copy

        data = copy.deepcopy(phase.data)
        pars = data["fmus"][self.mission.instance].setdefault("parameters", {})
        for j in range(1, 5):
            pars[f"joint{j}.clearance"] = 0.0
            pars[f"joint{j}.wear.enabled"] = False
            pars[f"joint{j}.wear.profile_file"] = ""
            pars[f"joint{j}.wear.profile_output"] = ""
        return data

    def sample(self, states: dict, runs: list[tuple[Phase, Path, Path]]) -> Sample:
        """The rates and indices from the runs of one update: (phase, its run dir, its ideal run dir)."""
        rates = {k: np.zeros_like(v) for k, v in states.items()}
        indices: dict[str, float] = {}
        for phase, run_dir, ideal_dir in runs:
            for j in self.joints:
                b, jr = W.read_profile(run_dir / f"joint{j}.csv", self.nodes, f"joint{j} profile of {run_dir}")
                rates[f"joint{j}.bearing"] += phase.share * (b - states[f"joint{j}.bearing"]) / phase.cycles
                rates[f"joint{j}.journal"] += phase.share * (jr - states[f"joint{j}.journal"]) / phase.cycles
            idx = self.indices(phase, run_dir, ideal_dir)
            for k, v in idx.items():
                if len(self.mission.phases) > 1:
                    indices[f"{phase.name}.{k}"] = v
                indices[k] = max(indices.get(k, -math.inf), v)  # the worst phase
        for k in rates:  # a profile never heals: round-off of (end - start) below zero is no wear
            np.maximum(rates[k], 0.0, out=rates[k])
        return Sample(rates, indices)

    def indices(self, phase: Phase, run_dir: Path, ideal_dir: Path) -> dict[str, float]:
        inst = self.mission.instance
        cols, data = read_timeseries(run_dir / "timeseries.csv")
        icols, idata = read_timeseries(ideal_dir / "timeseries.csv")
        need = [f"{inst}.shaft_speed", f"{inst}.shaft_angle"]
        for c in need:
            if c not in cols or c not in icols:
                raise ValueError(f"{phase.scenario}: the indices need {c} among [outputs] variables")
        t, w, th = data[:, 0], data[:, cols.index(need[0])], data[:, cols.index(need[1])]
        ti, wi, thi = idata[:, 0], idata[:, icols.index(need[0])], idata[:, icols.index(need[1])]
        if t.shape != ti.shape:
            raise ValueError(f"{phase.scenario}: the run and its ideal run are on different output grids")
        last = phase.cycles * phase.period
        start = t[-1] - last
        ta, a = metrics.interval_rate(t, w, ALPHA_INTERVAL)
        _, ai = metrics.interval_rate(ti, wi, ALPHA_INTERVAL)
        return {
            "omega_error": 100 * abs(metrics.rel_error(metrics.peak(t, w, last=last), metrics.peak(ti, wi, last=last))),
            "alpha_rms": 100 * metrics.rms_index(ta, a, ai, start=start),
            "angle_error": DEG * metrics.peak(t, th - thi, last=last),
        }

    # --- multiscale.Model ----------------------------------------------------------------------
    def observe(self, states: dict, sample: Sample) -> dict[str, float]:
        out: dict[str, float] = {}
        for j in self.joints:
            b, jr = states[f"joint{j}.bearing"], states[f"joint{j}.journal"]
            depth = W.depth_max(b, jr)
            out[f"joint{j}.clearance_max"] = self.c0[j] + depth
            out[f"joint{j}.depth_max"] = depth
            out[f"joint{j}.depth_mean"] = float(b.mean() + jr.mean())
            out[f"joint{j}.volume"] = W.volume(b, jr, self.rb, self.rb - self.c0[j], self.length)
        out.update(sample.indices)
        return out

    def allowed_cycles(self, states: dict, rates: dict) -> float:
        n = math.inf
        for j in self.joints:
            c = self.c0[j] + W.depth_max(states[f"joint{j}.bearing"], states[f"joint{j}.journal"])
            rate = float(rates[f"joint{j}.bearing"].max() + rates[f"joint{j}.journal"].max())
            n = min(n, increment_limited(c, rate, self.mission.max_increment))
        return n
