"""numba's cache of the physics packages' kernels in the source tree (jit.py): an edit of any module of
a package gives its kernels a new cache, also those of a module that is unchanged but calls into the
edited one (numba checks a cached kernel against its own file only: wear.py's changes were not seen
by dynamics.py's kernels)."""

import filecmp
import shutil
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]

CALLEE = """from .jit import njit


@njit(cache=True)
def f(x):
    return x + {step}
"""
CALLER = """from .jit import njit
from .callee import f


@njit(cache=True)
def g(x):
    return 2.0 * f(x)
"""
RUN = "import kernels_pkg.caller as c; print(c.g(1.0), c.g.stats.cache_hits.get(c.g.signatures[0], 0))"


def _run(where: Path) -> tuple[float, int]:
    out = subprocess.run([sys.executable, "-c", RUN], cwd=where, capture_output=True, text=True, check=True)
    value, hits = out.stdout.split()
    return float(value), int(hits)


def test_an_edit_of_a_callee_module_reaches_the_cached_caller(tmp_path):
    pkg = tmp_path / "kernels_pkg"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("")
    shutil.copy(ROOT / "fmus" / "linkage" / "jit.py", pkg / "jit.py")
    (pkg / "caller.py").write_text(CALLER)
    (pkg / "callee.py").write_text(CALLEE.format(step=1.0))
    assert _run(tmp_path) == (4.0, 0)  # compiled
    assert _run(tmp_path) == (4.0, 1)  # from the cache
    (pkg / "callee.py").write_text(CALLEE.format(step=2.0))  # caller.py untouched
    assert _run(tmp_path) == (6.0, 0)  # compiled again, not the stale 4.0
    assert _run(tmp_path) == (6.0, 1)
    assert len(list((pkg / "__pycache__").glob("kernels_pkg-*"))) == 2


def test_both_physics_packages_key_their_kernels_the_same_way():
    assert filecmp.cmp(ROOT / "fmus" / "linkage" / "jit.py", ROOT / "fmus" / "ema" / "jit.py", shallow=False)
