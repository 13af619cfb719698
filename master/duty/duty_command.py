"""`flapcosim duty FILE.toml [--out DIR]`: the EMA's heating over a duty and its energy per flap cycle.

DIR (default results/<name>) holds
  duty.json             the heating study's updates (time, node temperatures, mean losses of the
                        cycle run there) and the energy study's cycles; rewritten after every update
  temperatures.csv      time [s], winding, stator, magnet, housing [K]: the thermal network between
                        updates (exact for each update's mean losses)
  energy_per_cycle.csv  per scenario: period and the energies [J] of one cycle
  energy_per_cycle.md   the same as a table
  figures/              winding_temperature.png, energy_per_cycle.png
"""

from __future__ import annotations

import json
import os
import time
from pathlib import Path

from ..cosim.errors import InputError


def add_arguments(p) -> None:
    p.add_argument("file", help="a duty file (scenarios/duty/*.toml)")
    p.add_argument("--out", metavar="DIR", help="results folder (default results/<name>)")
    p.add_argument("--set", action="append", metavar="KEY=VALUE",
                   help="override the duty file (heating.X, energy.X) or the scenarios (INSTANCE.VARIABLE)")
    p.add_argument("--no-figures", action="store_true", help="skip the figures")
    p.add_argument("--quiet", action="store_true", help="no progress lines")


def _write_json(path: Path, data: dict) -> None:
    tmp = path.with_name(f".{path.name}.tmp")
    tmp.write_text(json.dumps(data, indent=1, default=float))
    os.replace(tmp, path)


ENERGY_COLUMNS = ("electrical", "mechanical", "copper", "iron", "inverter", "friction", "damping", "stored")


def _energy_table(rows: list[dict]) -> str:
    head = "| scenario | period [s] | " + " | ".join(("stored change" if c == "stored" else c) + " [J]"
                                                   for c in ENERGY_COLUMNS) + " |"
    lines = [head, "|" + "---|" * (len(ENERGY_COLUMNS) + 2)]
    for r in rows:
        lines.append(f"| {r['scenario']} | {r['period']:g} | "
                     + " | ".join(f"{r['energy'][c]:.4g}" for c in ENERGY_COLUMNS) + " |")
    return "\n".join(lines) + "\n"


def run(a) -> int:
    from ..cosim.interrupt import stop_on_signals

    with stop_on_signals():
        return _run(a)


def _run(a) -> int:
    from ..cosim.overrides import parse_set
    from .dutyfile import load_duty

    duty = load_duty(a.file, parse_set(a.set))
    out = Path(a.out) if a.out else Path("results") / duty.name
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise InputError(f"--out {out}: {e.strerror}") from None
    say = (lambda s: None) if a.quiet else (lambda s: print(s, flush=True))
    result = {"name": duty.name, "file": str(duty.file), "status": "running", "heating": None, "energy": []}
    t_start = time.perf_counter()
    status = 0
    try:
        if duty.heating is not None:
            _heating(duty, out, result, say)
        if duty.energy:
            _energy(duty, out, result, say)
        result["status"] = "ok"
    except RuntimeError as e:  # a run failed: keep what was computed
        result["status"] = "failed"
        result["message"] = str(e)
        print(f"duty {duty.name}: {e}", flush=True)
        status = 1
    result["wall_time_s"] = time.perf_counter() - t_start
    _write_json(out / "duty.json", result)
    if not a.no_figures:
        from .figures import write_figures

        write_figures(out, result)
    say(f"duty {duty.name}: {result['status']} in {result['wall_time_s']:.1f} s -> {out}")
    return status


def _heating(duty, out: Path, result: dict, say) -> None:
    from .heating import run_heating

    h = duty.heating
    result["heating"] = {"scenario": str(h.case.scenario), "period": h.case.period, "duration": h.duration,
                         "max_step": h.max_step, "updates": []}

    def on_update(loop):
        row = dict(loop.history.updates[-1])
        row["time"] = row["cycles"] * h.case.period
        result["heating"]["updates"].append(row)
        _write_json(out / "duty.json", result)
        say(f"  t = {row['time']:8.1f} s  winding {row['temperature.winding'] - 273.15:6.2f} degC  "
            f"magnet {row['temperature.rotor'] - 273.15:6.2f} degC")

    model, loop = run_heating(h, duty.instance, on_update)
    result["heating"]["simulated_cycles"] = model.simulated_cycles
    result["heating"]["simulated_time_s"] = model.simulated_cycles * h.case.period
    lines = ["time_s,winding_K,stator_K,magnet_K,housing_K"]
    for t, temps in model.curve:
        lines.append(f"{t:.6g}," + ",".join(f"{v:.6f}" for v in temps))
    (out / "temperatures.csv").write_text("\n".join(lines) + "\n")


def _energy(duty, out: Path, result: dict, say) -> None:
    import numpy as np

    from ..ema.parameters import P_TAMB
    from .cycles import ema_parameters, run_cycle

    rows = []
    for case in duty.energy:
        p = ema_parameters(case.data, duty.instance)
        t_a = float(p[P_TAMB])
        rises = [case.data["fmus"][duty.instance].get("parameters", {}).get(f"thermal.initial_rise.{n}", 0.0)
                 for n in ("winding", "stator", "rotor", "housing")]
        cyc = run_cycle(case, duty.instance, t_a + np.array(rises, dtype=float), t_a)
        row = {"scenario": case.name, "period": case.period, "energy": cyc["energy"]}
        rows.append(row)
        result["energy"].append(row)
        say(f"  {case.name}: {cyc['energy']['electrical']:.1f} J in, {cyc['energy']['mechanical']:.1f} J to the load "
            f"per cycle")
    lines = ["scenario,period_s," + ",".join(f"{c}_J" for c in ENERGY_COLUMNS)]
    for r in rows:
        lines.append(f"{r['scenario']},{r['period']:g}," + ",".join(f"{r['energy'][c]:.6g}" for c in ENERGY_COLUMNS))
    (out / "energy_per_cycle.csv").write_text("\n".join(lines) + "\n")
    (out / "energy_per_cycle.md").write_text(_energy_table(rows))
