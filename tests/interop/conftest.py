"""Fixtures of the SSP tests: the demo oscillator FMUs, and C FMUs compiled here (the first-order
lag of tests/master/c_fmu, a variant of it whose input is in millimetres, and a counter with
Integer, Boolean and Enumeration variables)."""

import shutil
import subprocess
import zipfile
from pathlib import Path

import pytest

HERE = Path(__file__).parent
LAG = HERE.parent / "master" / "c_fmu"


def compile_fmu(out: Path, source: Path, identifier: str, model_description: str) -> Path:
    import fmpy

    cc = shutil.which("cc") or shutil.which("gcc")
    if cc is None:
        pytest.fail("no C compiler (cc/gcc) on this machine: the C-FMU tests need one")
    lib = out / f"{identifier}.so"
    subprocess.run([cc, "-shared", "-fPIC", "-O2", f"-I{Path(fmpy.__file__).parent / 'c-code'}", str(source),
                    "-o", str(lib), "-lm"], check=True)
    fmu = out / f"{out.name}.fmu"
    with zipfile.ZipFile(fmu, "w") as z:
        z.writestr("modelDescription.xml", model_description)
        z.write(lib, f"binaries/linux64/{identifier}.so")
    return fmu


@pytest.fixture(scope="session")
def oscillator(project_fmu):
    return {"mass": project_fmu("OscillatorMass"), "coupling": project_fmu("OscillatorCoupling")}


@pytest.fixture(scope="session")
def lag_mm(tmp_path_factory):
    """The lag with its input u in mm (a unit the SSP reader converts to) and a DefaultExperiment step."""
    md = (LAG / "modelDescription.xml").read_text()
    md = md.replace('<Unit name="m"><BaseUnit m="1"/></Unit>', '<Unit name="mm"><BaseUnit m="1" factor="0.001"/></Unit>')
    md = md.replace('<Real start="0" unit="m"/>', '<Real start="0" unit="mm"/>')
    md = md.replace("<ModelVariables>", '<DefaultExperiment stepSize="0.002"/>\n  <ModelVariables>')
    assert 'unit="mm"' in md and "DefaultExperiment" in md
    return compile_fmu(tmp_path_factory.mktemp("LagMM"), LAG / "lag.c", "lag", md)


@pytest.fixture(scope="session")
def counter(tmp_path_factory):
    c = HERE / "c_fmu"
    return compile_fmu(tmp_path_factory.mktemp("Counter"), c / "counter.c", "counter",
                       (c / "modelDescription.xml").read_text())
