"""The project's own FMUs: where their sources are, and a build cache.

A scenario names a project FMU by its model identifier (`fmu = "EMA"`); `ensure`
returns a built FMU that matches the current sources, building it when it is
missing or stale.  The cache key is a hash of every source file that goes into
the FMU plus the builder itself, so an edit anywhere rebuilds.
"""

from __future__ import annotations

import hashlib
import os
import sys
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from importlib import metadata
from pathlib import Path

from . import fmubuild

HERE = Path(__file__).resolve().parent


@dataclass(frozen=True)
class ProjectFMU:
    identifier: str  # model identifier and file stem: EMA -> EMA.fmu
    cli_name: str  # `flapcosim build <cli_name>`
    package_name: str  # top-level name of the physics package inside the FMU (unique per FMU)
    import_name: str  # the installed package holding the sources
    slave_file: str = fmubuild.SLAVE_FILE  # the pythonfmu adapter, in the source folder

    @property
    def source_dir(self) -> Path:
        import importlib

        return Path(importlib.import_module(self.import_name).__file__).resolve().parent

    def source_hash(self) -> str:
        h = hashlib.sha256()
        files = sorted(self.source_dir.glob("*.py")) + [
            HERE / "fmubuild.py",
            HERE / "fmu_numba_cache.py",
            HERE / "fmu_guards.py",
            HERE / "units.py",
        ]
        for f in files:
            h.update(f.name.encode())
            h.update(f.read_bytes())
        import pythonfmu

        h.update(pythonfmu.__version__.encode())
        # the FMU holds its kernels compiled for this Python, numba and numpy (fmubuild._compile_ahead)
        h.update(f"{sys.version} {metadata.version('numba')} {metadata.version('numpy')}".encode())
        return h.hexdigest()[:16]


REGISTRY: dict[str, ProjectFMU] = {
    p.identifier: p
    for p in (
        ProjectFMU("EMA", "ema", "flap_ema", "flapcosim.ema"),
        ProjectFMU("Linkage", "linkage", "flap_linkage", "flapcosim.linkage"),
        # two halves of a linear two-mass oscillator: the demo and the master's tests
        ProjectFMU("OscillatorMass", "oscillator-mass", "flap_demo_mass", "flapcosim.demo", "mass_slave.py"),
        ProjectFMU("OscillatorCoupling", "oscillator-coupling", "flap_demo_coupling", "flapcosim.demo", "coupling_slave.py"),
    )
}

# what `flapcosim build all` builds: the FMUs of the flap system
PRODUCT_FMUS = ("EMA", "Linkage")


def by_cli_name(name: str) -> ProjectFMU:
    for p in REGISTRY.values():
        if p.cli_name == name:
            return p
    raise KeyError(name)


def available(p: ProjectFMU) -> bool:
    """Whether the sources of `p` exist in this checkout (its slave file is there)."""
    try:
        return (p.source_dir / p.slave_file).is_file()
    except ImportError:
        return False


def cache_dir() -> Path:
    base = os.environ.get("FLAPCOSIM_CACHE") or os.path.join(
        os.environ.get("XDG_CACHE_HOME") or os.path.expanduser("~/.cache"), "flapcosim"
    )
    return Path(base)


def _target(p: ProjectFMU) -> Path:
    """Where the build of `p`'s current sources is cached."""
    return cache_dir() / "fmus" / f"{p.identifier}-{p.source_hash()}" / f"{p.identifier}.fmu"


def _build(p: ProjectFMU, target: Path) -> Path:
    fmubuild.build_python_fmu(p.source_dir, p.slave_file, p.package_name, target)
    return target


def ensure(identifier: str) -> Path:
    """Path of an up-to-date build of the project FMU `identifier` (built if needed)."""
    p = REGISTRY[identifier]
    target = _target(p)
    return target if target.is_file() else _build(p, target)


def ensure_all(identifiers) -> list[Path]:
    """`ensure` of each; the ones to build are built at the same time (each build is a child process,
    and most of one is compiling the FMU's kernels on one core)."""
    targets = {i: _target(REGISTRY[i]) for i in identifiers}
    stale = [i for i, t in targets.items() if not t.is_file()]
    if len(stale) > 1:
        with ThreadPoolExecutor(len(stale)) as pool:
            list(pool.map(lambda i: _build(REGISTRY[i], targets[i]), stale))  # raises the first build's error
    elif stale:
        _build(REGISTRY[stale[0]], targets[stale[0]])
    return [targets[i] for i in identifiers]


def build(identifier: str, out_dir: Path) -> Path:
    """Build the project FMU `identifier` as out_dir/<identifier>.fmu."""
    p = REGISTRY[identifier]
    return fmubuild.build_python_fmu(p.source_dir, p.slave_file, p.package_name, Path(out_dir) / f"{p.identifier}.fmu")
