"""FMI behaviour other tools exercise, on both project FMUs, with fmpy directly (no flapcosim master).

Every run is short (tens of steps at 1e-4 s): what is tested is the FMI life cycle, not the physics.
"""

import math
import subprocess
import sys
import zipfile

import numpy as np
import pytest
from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave
from fmpy.validation import validate_fmu

H = 1e-4
DRIVE = {"EMA": ("position_command", 0.002), "Linkage": ("nut_velocity", 0.01)}
PARAM = {"EMA": ("motor.resistance", 0.5), "Linkage": ("drive.damping", 1e4)}  # non-default, changes the answer


@pytest.fixture(scope="module", params=["EMA", "Linkage"])
def fmu(request, project_fmu, tmp_path_factory):
    path = project_fmu(request.param)
    md = read_model_description(str(path))
    unzipped = extract(str(path), unzipdir=str(tmp_path_factory.mktemp(request.param)))
    return request.param, path, md, unzipped


class Inst:
    """One plain fmpy instance; `run` drives it with a constant input and returns the outputs per step."""

    count = 0

    def __init__(self, fmu, parameters=None, name=None):
        ident, _, md, unzipped = fmu
        Inst.count += 1
        self.ident, self.md = ident, md
        self.vr = {v.name: v.valueReference for v in md.modelVariables}
        self.out = [self.vr[o.variable.name] for o in md.outputs]
        self.f = FMU2Slave(guid=md.guid, unzipDirectory=unzipped, modelIdentifier=ident,
                           instanceName=name or f"{ident}{Inst.count}")
        self.f.instantiate()
        self.start(parameters)

    def start(self, parameters=None):
        self.f.setupExperiment(startTime=0.0)
        for k, v in (parameters or {}).items():
            self.f.setReal([self.vr[k]], [v])
        self.f.enterInitializationMode()
        self.f.exitInitializationMode()

    def run(self, n0, n, value=None):
        name, default = DRIVE[self.ident]
        rows = []
        for i in range(n0, n0 + n):
            self.f.setReal([self.vr[name]], [default if value is None else value])
            self.f.doStep(currentCommunicationPoint=i * H, communicationStepSize=H)
            rows.append(self.f.getReal(self.out))
        return np.array(rows)

    def free(self):
        self.f.terminate()
        self.f.fmi2FreeInstance(self.f.component)  # not fmpy's freeInstance: it unloads the library


def test_fmpy_validate_and_flapcosim_validate_are_clean(fmu):
    _, path, md, _ = fmu
    assert validate_fmu(str(path)) == []
    assert md.coSimulation.needsExecutionTool is False  # PyFMI refuses needsExecutionTool="true"
    proc = subprocess.run([sys.executable, "-m", "flapcosim", "validate", str(path)], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "ok" in proc.stdout


def test_validate_reports_a_missing_initial_unknowns_and_exits_1(fmu, tmp_path):
    _, path, _, _ = fmu
    broken = tmp_path / path.name
    with zipfile.ZipFile(path) as z, zipfile.ZipFile(broken, "w") as out:
        for name in z.namelist():
            data = z.read(name)
            if name == "modelDescription.xml":
                text = data.decode()
                a, b = text.index("<InitialUnknowns>"), text.index("</InitialUnknowns>") + len("</InitialUnknowns>")
                data = (text[:a] + text[b:]).encode()
            out.writestr(name, data)
    proc = subprocess.run([sys.executable, "-m", "flapcosim", "validate", str(broken)], capture_output=True, text=True)
    assert proc.returncode == 1, proc.stdout + proc.stderr
    assert "InitialUnknowns" in proc.stdout


def test_full_call_sequence(fmu):
    """instantiate, setupExperiment, parameters, init mode (outputs readable there), steps,
    fmi2LastSuccessfulTime, terminate, freeInstance."""
    ident, _, md, unzipped = fmu
    vr = {v.name: v.valueReference for v in md.modelVariables}
    f = FMU2Slave(guid=md.guid, unzipDirectory=unzipped, modelIdentifier=ident, instanceName="sequence")
    f.instantiate(loggingOn=True)
    f.setupExperiment(startTime=0.0, stopTime=10 * H)
    name, value = PARAM[ident]
    f.setReal([vr[name]], [value])
    f.enterInitializationMode()
    outs = [o.variable.valueReference for o in md.outputs]
    assert all(map(math.isfinite, f.getReal(outs)))  # InitialUnknowns: calculated during initialisation
    f.setReal([vr[DRIVE[ident][0]]], [DRIVE[ident][1]])
    f.exitInitializationMode()
    for i in range(10):
        f.doStep(currentCommunicationPoint=i * H, communicationStepSize=H)
    assert f.getRealStatus(2) == pytest.approx(10 * H)  # fmi2LastSuccessfulTime
    assert f.getReal([vr[name]]) == [value]
    f.terminate()
    f.fmi2FreeInstance(f.component)


def test_non_finite_input_is_a_discard_and_a_saved_state_recovers(fmu):
    a = Inst(fmu)
    a.run(0, 20)
    state = a.f.getFMUstate()
    good = a.run(20, 20)
    a.f.setFMUstate(state)
    with pytest.raises(FMICallException) as e:
        a.run(20, 1, value=math.nan)
    assert e.value.status == 2  # fmi2Discard, not a crash
    assert a.f.getRealStatus(2) == pytest.approx(20 * H)  # fmi2LastSuccessfulTime: the start of that step
    a.f.setFMUstate(state)
    assert np.array_equal(a.run(20, 20), good)
    a.f.freeFMUstate(state)
    a.free()


@pytest.mark.parametrize("value", [math.nan, math.inf, -1.0])
def test_bad_parameter_is_refused_with_a_status_and_the_process_carries_on(fmu, value):
    """pythonfmu maps a Python exception to fmi2Fatal (there is no way to return fmi2Error from a
    pythonfmu 0.7 slave); what matters to a host is a status, a message, and a usable process."""
    ident, _, md, unzipped = fmu
    vr = {v.name: v.valueReference for v in md.modelVariables}
    name = "prsm.clearance" if ident == "EMA" else "joint1.clearance"  # both must be finite and >= 0
    f = FMU2Slave(guid=md.guid, unzipDirectory=unzipped, modelIdentifier=ident, instanceName="bad")
    f.instantiate(loggingOn=True)
    f.setupExperiment(startTime=0.0)
    f.setReal([vr[name]], [value])
    with pytest.raises(FMICallException) as e:
        f.enterInitializationMode()
        f.exitInitializationMode()
        f.getReal([md.outputs[0].variable.valueReference])
    assert e.value.status in (3, 4)
    f.fmi2FreeInstance(f.component)
    fresh = Inst(fmu)
    ref = fresh.run(0, 10)
    fresh.free()
    again = Inst(fmu)
    assert np.array_equal(again.run(0, 10), ref)
    again.free()


def test_repeated_instantiate_and_free_in_one_process(fmu):
    first = None
    for _ in range(5):
        a = Inst(fmu)
        y = a.run(0, 20)
        a.free()
        if first is None:
            first = y
        assert np.array_equal(y, first)


def test_two_instances_side_by_side_keep_their_own_state(fmu):
    ident = fmu[0]
    name, value = PARAM[ident]
    solo_a, solo_b = Inst(fmu), Inst(fmu, {name: value})
    ya, yb = solo_a.run(0, 30), solo_b.run(0, 30)
    solo_a.free()
    solo_b.free()
    assert not np.array_equal(ya, yb)  # the parameter matters, so sharing state would show
    a, b = Inst(fmu), Inst(fmu, {name: value})
    ra, rb = [], []
    for i in range(30):  # interleaved, step by step
        ra.append(a.run(i, 1)[0])
        rb.append(b.run(i, 1)[0])
    assert np.array_equal(np.array(ra), ya) and np.array_equal(np.array(rb), yb)
    a.free()
    b.free()


def test_reset_gives_the_first_run_again_and_restores_start_values(fmu):
    ident = fmu[0]
    name, value = PARAM[ident]
    a = Inst(fmu, {name: value})
    first = a.run(0, 30)
    a.f.reset()
    a.start({name: value})
    assert np.array_equal(a.run(0, 30), first)
    a.f.reset()  # back to the state after instantiation: the parameter is at its start value again
    a.start()
    default = Inst(fmu)
    assert np.array_equal(a.run(0, 30), default.run(0, 30))
    a.free()
    default.free()


def test_state_save_restore_and_serialised_into_a_second_instance(fmu):
    ident = fmu[0]
    name, value = PARAM[ident]
    a = Inst(fmu, {name: value})
    a.run(0, 20)
    state = a.f.getFMUstate()
    blob = a.f.serializeFMUstate(state)
    first = a.run(20, 20)
    a.f.setFMUstate(state)
    assert np.array_equal(a.run(20, 20), first)
    b = Inst(fmu)  # default parameters: the state brings a's along
    s2 = b.f.deSerializeFMUstate(blob)
    b.f.setFMUstate(s2)
    assert np.array_equal(b.run(20, 20), first)
    a.f.freeFMUstate(state)
    b.f.freeFMUstate(s2)
    a.free()
    b.free()
