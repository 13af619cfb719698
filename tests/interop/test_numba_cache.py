"""A project FMU's compiled kernels survive a new extraction (as Ecos and libcosim extract anew).

Each child process unzips EMA.fmu into a folder of its own, as those masters do, instantiates it
with fmpy and takes one step; numba's cache log (NUMBA_DEBUG_CACHE) says whether the kernels were
compiled and saved, or loaded.  Before fmu_numba_cache, every new folder compiled them again.
The FMUs carry their kernels compiled ahead of time (test_ahead_of_time.py); this is the FMU
built without them, as where that build is not possible.
"""

import os
import subprocess
import sys

from flapcosim.fmutools.fmubuild import build_python_fmu
from flapcosim.fmutools.project_fmus import REGISTRY

CHILD = """
import os, sys, tempfile
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave
path = sys.argv[1]
md = read_model_description(path)
f = FMU2Slave(guid=md.guid, unzipDirectory=extract(path, tempfile.mkdtemp()),
              modelIdentifier=md.coSimulation.modelIdentifier, instanceName="x")
f.instantiate(); f.setupExperiment(startTime=0.0); f.enterInitializationMode(); f.exitInitializationMode()
f.doStep(0.0, 1e-4)
print("stepped", flush=True)
os._exit(0)
"""


def _run(fmu, cache):
    env = {**os.environ, "FLAPCOSIM_CACHE": str(cache), "NUMBA_DEBUG_CACHE": "1"}
    p = subprocess.run([sys.executable, "-c", CHILD, str(fmu)], capture_output=True, text=True, env=env,
                       timeout=600)
    assert p.returncode == 0 and "stepped" in p.stdout, p.stderr[-2000:]
    return p.stdout.count("data saved"), p.stdout.count("data loaded")


def test_a_second_extraction_loads_the_compiled_kernels(tmp_path):
    ema = REGISTRY["EMA"]
    fmu = build_python_fmu(ema.source_dir, ema.slave_file, ema.package_name, tmp_path / "EMA.fmu",
                           ahead_of_time=False)
    saved, loaded = _run(fmu, tmp_path / "cache")
    assert saved > 0 and loaded == 0  # compiled once, into the cache outside the extraction
    assert any((tmp_path / "cache" / "numba").iterdir())
    saved, loaded = _run(fmu, tmp_path / "cache")  # another new folder
    assert saved == 0 and loaded > 0
