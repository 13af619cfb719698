"""Fixtures of the master's tests: the demo oscillator FMUs and a C FMU compiled here."""

import shutil
import subprocess
import zipfile
from pathlib import Path

import pytest

HERE = Path(__file__).parent


@pytest.fixture(scope="session")
def oscillator(project_fmu):
    """Paths of the two halves of the linear two-mass oscillator (pythonfmu FMUs)."""
    return {"mass": project_fmu("OscillatorMass"), "coupling": project_fmu("OscillatorCoupling")}


@pytest.fixture(scope="session")
def lag_fmu(tmp_path_factory):
    """A first-order lag FMU written in C, compiled with the system compiler against fmpy's FMI headers."""
    import fmpy

    cc = shutil.which("cc") or shutil.which("gcc")
    if cc is None:
        pytest.fail("no C compiler (cc/gcc) on this machine: the C-FMU tests need one")
    headers = Path(fmpy.__file__).parent / "c-code"
    out = tmp_path_factory.mktemp("lag")
    lib = out / "lag.so"
    subprocess.run([cc, "-shared", "-fPIC", "-O2", f"-I{headers}", str(HERE / "c_fmu" / "lag.c"), "-o", str(lib),
                    "-lm"], check=True)
    fmu = out / "Lag.fmu"
    with zipfile.ZipFile(fmu, "w") as z:
        z.write(HERE / "c_fmu" / "modelDescription.xml", "modelDescription.xml")
        z.write(lib, "binaries/linux64/lag.so")
    return fmu


def write_scenario(path: Path, text: str) -> Path:
    path.write_text(text)
    return path


@pytest.fixture(scope="session")
def me_fmus(tmp_path_factory):
    """The FMI 2.0 Model Exchange test FMUs written in C (tests/master/me_fmu): name -> FMU path."""
    import fmpy

    cc = shutil.which("cc") or shutil.which("gcc")
    if cc is None:
        pytest.fail("no C compiler (cc/gcc) on this machine: the C-FMU tests need one")
    headers = Path(fmpy.__file__).parent / "c-code"
    src = HERE / "me_fmu"
    out = tmp_path_factory.mktemp("me_fmu")
    fmus = {}
    for name in ("ball", "stairs", "osc", "load"):
        lib = out / f"{name}.so"
        subprocess.run([cc, "-shared", "-fPIC", "-O2", f"-I{headers}", f"-I{src}", str(src / f"{name}.c"),
                        "-o", str(lib), "-lm"], check=True)
        fmu = fmus[name] = out / f"{name}.fmu"
        with zipfile.ZipFile(fmu, "w") as z:
            z.write(src / f"{name}.xml", "modelDescription.xml")
            z.write(lib, f"binaries/linux64/{name}.so")
    fmus["stairs_both"] = out / "stairs_both.fmu"  # the staircase with both interfaces
    with zipfile.ZipFile(fmus["stairs_both"], "w") as z:
        z.write(src / "stairs_both.xml", "modelDescription.xml")
        z.write(out / "stairs.so", "binaries/linux64/stairs.so")
    return fmus


@pytest.fixture(scope="session")
def fmi3_fmus(tmp_path_factory):
    """The FMI 3.0 test FMUs written in C (tests/master/fmi3_fmu): the staircase (co-simulation) and
    the bouncing ball (Model Exchange), the decays with array variables (both); name -> FMU path."""
    import fmpy

    cc = shutil.which("cc") or shutil.which("gcc")
    if cc is None:
        pytest.fail("no C compiler (cc/gcc) on this machine: the C-FMU tests need one")
    src = HERE / "fmi3_fmu"
    out = tmp_path_factory.mktemp("fmi3_fmu")
    fmus = {}
    for name in ("stairs3", "ball3", "decay3"):
        lib = out / f"{name}.so"
        subprocess.run([cc, "-shared", "-fPIC", "-O2", "-fvisibility=hidden",
                        f"-I{Path(fmpy.__file__).parent / 'c-code'}", str(src / f"{name}.c"), "-o", str(lib), "-lm"],
                       check=True)
        fmu = fmus[name] = out / f"{name}.fmu"
        with zipfile.ZipFile(fmu, "w") as z:
            z.write(src / f"{name}.xml", "modelDescription.xml")
            z.write(lib, f"binaries/x86_64-linux/{name}.so")
    fmus["stairs3_events"] = out / "stairs3_events.fmu"  # the staircase with event mode (hasEventMode)
    with zipfile.ZipFile(fmus["stairs3_events"], "w") as z:
        z.write(src / "stairs3_events.xml", "modelDescription.xml")
        z.write(out / "stairs3.so", "binaries/x86_64-linux/stairs3.so")
    return fmus


@pytest.fixture(scope="session")
def fmi3_stairs(fmi3_fmus):
    return fmi3_fmus["stairs3"]
