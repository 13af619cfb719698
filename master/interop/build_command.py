"""`flapcosim build [ema|linkage|all]`: the project's FMUs as files, for other tools."""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

from ..cosim.errors import InputError


def add_arguments(p) -> None:
    p.add_argument("which", nargs="?", default="all", help="ema, linkage or all")
    p.add_argument("--out", default=".", help="folder for EMA.fmu / Linkage.fmu")


def run(a) -> int:
    from ..fmutools import project_fmus

    names = project_fmus.PRODUCT_FMUS if a.which == "all" else None
    if names is None:
        try:
            names = (project_fmus.by_cli_name(a.which).identifier,)
        except KeyError:
            choices = ", ".join(["all"] + [p.cli_name for p in project_fmus.REGISTRY.values()])
            raise InputError(f"flapcosim build: unknown FMU {a.which!r} (choose from {choices})") from None
    out = Path(a.out)
    for ident in names:
        if not project_fmus.available(project_fmus.REGISTRY[ident]):
            raise InputError(f"flapcosim build: {ident} has no sources in this installation")
    with ThreadPoolExecutor(len(names)) as pool:  # each build is a child process: side by side
        builds = [pool.submit(project_fmus.build, ident, out) for ident in names]
        for build in builds:
            try:
                print(build.result())
            except project_fmus.fmubuild.BuildError as e:
                raise InputError(str(e)) from None
    return 0
