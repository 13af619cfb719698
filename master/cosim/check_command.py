"""`flapcosim check SCENARIO`: load the FMUs, apply parameters, validate connections; no stepping."""

from __future__ import annotations

from .run_command import warn_ignored


def add_arguments(p) -> None:
    p.add_argument("scenario")
    p.add_argument("--set", action="append", metavar="INSTANCE.VARIABLE=VALUE")
    p.add_argument("--step", type=float, help="communication step [s] (an SSP package without one needs it)")


def run(a) -> int:
    from .budget import estimate, oversized
    from .overrides import parse_set
    from .runner import check_scenario
    from .scenario_files import load

    sc = load(a.scenario, parse_set(a.set), step=a.step)
    warn_ignored(sc)
    system = check_scenario(sc)
    print(f"{sc.file}: ok: {len(system.models)} instances, {len(system.connections)} connections, "
          f"{len(system.master_inputs)} master inputs, {len(system.recorded)} recorded variables")
    print(f"  {estimate(system).describe()}")
    why = oversized(system, None)
    if why:
        print(f"  run refuses it without --force: {why}")
    return 0
