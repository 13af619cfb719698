"""SSP 1.0 packages as other tools write them, run by flapcosim against the same system as a flat
TOML scenario.

The packages are written here, per the SSP 1.0 standard (SystemStructureDescription, ParameterValues
and ParameterMapping schemas), with the project's FMUs: a two-level hierarchy of systems, each
connection transformation, .ssv and .ssm parameters, mixed units, a missing step size, and what
is refused.  Where the arithmetic is the same the results must be equal bit for bit.
"""

import json
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest

from flapcosim.cosim.errors import InputError
from flapcosim.cosim.runner import run_scenario
from flapcosim.cosim.scenario_files import load

NS = ('xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription" '
      'xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon" '
      'xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues" '
      'xmlns:ssm="http://ssp-standard.org/SSP1/SystemStructureParameterMapping" '
      'xmlns:oms="https://raw.githubusercontent.com/OpenModelica/OMSimulator/master/schema/oms.xsd"')
OMS_STEP = ('<ssd:Annotations><ssc:Annotation type="org.openmodelica"><oms:Annotations><oms:SimulationInformation>'
            '<oms:FixedStepMaster description="oms-ma" stepSize="{}"/></oms:SimulationInformation></oms:Annotations>'
            '</ssc:Annotation></ssd:Annotations>')


def ssd(system: str, name="pkg", extra="", stop=1.0) -> str:
    return (f'<?xml version="1.0" encoding="UTF-8"?>\n<ssd:SystemStructureDescription {NS} version="1.0" '
            f'name="{name}">{system}{extra}<ssd:DefaultExperiment startTime="0" stopTime="{stop}"/>'
            f'</ssd:SystemStructureDescription>')


def params(**values) -> str:
    """An inline parameter set: name=value or name=(value, unit)."""
    out = []
    for k, v in values.items():
        v, unit = v if isinstance(v, tuple) else (v, None)
        kind = "Boolean" if isinstance(v, bool) else "Integer" if isinstance(v, int) else "Real"
        u = f' unit="{unit}"' if unit else ""
        out.append(f'<ssv:Parameter name="{k}"><ssv:{kind} value="{str(v).lower() if kind == "Boolean" else v}"{u}/>'
                   f'</ssv:Parameter>')
    return ("<ssd:ParameterBindings><ssd:ParameterBinding><ssd:ParameterValues><ssv:ParameterSet version=\"1.0\" "
            f"name=\"p\"><ssv:Parameters>{''.join(out)}</ssv:Parameters></ssv:ParameterSet></ssd:ParameterValues>"
            "</ssd:ParameterBinding></ssd:ParameterBindings>")


def conn(a, b, inner="", **attrs) -> str:
    """<ssd:Connection> from 'Element.connector' (or 'connector' of the system itself) to another."""
    def ends(side, ref):
        elem, dot, c = ref.rpartition(".")
        return (f' {side}Element="{elem}"' if dot else "") + f' {side}Connector="{c}"'
    more = "".join(f' {k}="{v}"' for k, v in attrs.items())
    return f"<ssd:Connection{ends('start', a)}{ends('end', b)}{more}>{inner}</ssd:Connection>"


def connector(name, kind, unit=None):
    u = f' unit="{unit}"' if unit else ""
    return f'<ssd:Connector name="{name}" kind="{kind}"><ssc:Real{u}/></ssd:Connector>'


def linear(factor, offset=0.0):
    return f'<ssc:LinearTransformation factor="{factor}" offset="{offset}"/>'


def pack(tmp_path, name, ssd_text, files) -> Path:
    path = tmp_path / f"{name}.ssp"
    with zipfile.ZipFile(path, "w") as z:
        z.writestr("SystemStructure.ssd", ssd_text)
        for arc, src in files.items():
            if isinstance(src, str):
                z.writestr(arc, src)
            else:
                z.write(src, arc)
    return path


def run(path, **kw):
    res = run_scenario(load(path, **kw))
    assert res.ok, res.message
    return res


def equal(a, b, columns):
    assert a.columns == b.columns
    for c in columns:
        assert np.array_equal(a[c], b[c]), c


# -- a two-level hierarchy, linear transformations, .ssv + .ssm, prefix, precedence ---------------

ROOT_SSV = """<?xml version="1.0" encoding="UTF-8"?>
<ssv:ParameterSet xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues"
  xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon" version="1.0" name="root">
  <ssv:Parameters>
    <ssv:Parameter name="start"><ssv:Real value="1200" unit="mm"/></ssv:Parameter>
    <ssv:Parameter name="spring"><ssv:Real value="12"/></ssv:Parameter>
    <ssv:Parameter name="coupling.dc"><ssv:Real value="0.3"/></ssv:Parameter>
  </ssv:Parameters>
  <ssv:Units><ssc:Unit name="mm"><ssc:BaseUnit m="1" factor="0.001"/></ssc:Unit></ssv:Units>
</ssv:ParameterSet>"""
ROOT_SSM = """<?xml version="1.0" encoding="UTF-8"?>
<ssm:ParameterMapping xmlns:ssm="http://ssp-standard.org/SSP1/SystemStructureParameterMapping"
  xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon" version="1.0">
  <ssm:MappingEntry source="start" target="Plant.Inner.mass.x0"/>
  <ssm:MappingEntry source="spring" target="coupling.kc"><ssc:LinearTransformation factor="2" offset="1"/></ssm:MappingEntry>
</ssm:ParameterMapping>"""


def nested_ssd():
    mass = (f'<ssd:Component name="mass" source="resources/OscillatorMass.fmu">{params(x0=0.5, d=0.1)}'
            '</ssd:Component>')
    ports = connector("x", "output", "m") + connector("v", "output") + connector("force", "input", "N")
    inner = (f'<ssd:System name="Inner"><ssd:Connectors>{ports}</ssd:Connectors><ssd:Elements>{mass}</ssd:Elements>'
             f'<ssd:Connections>{conn("mass.x", "x")}{conn("mass.v", "v")}{conn("force", "mass.force")}'
             '</ssd:Connections></ssd:System>')
    prefixed = params(k=40.0).replace("<ssd:ParameterBinding>", '<ssd:ParameterBinding prefix="Inner.mass.">')
    plant = (f'<ssd:System name="Plant"><ssd:Connectors>{ports}</ssd:Connectors>{prefixed}'
             f'<ssd:Elements>{inner}</ssd:Elements><ssd:Connections>{conn("Inner.x", "x")}'
             f'{conn("Inner.v", "v", linear(0.5))}{conn("force", "Inner.force")}</ssd:Connections></ssd:System>')
    root = ('<ssd:System name="root"><ssd:ParameterBindings><ssd:ParameterBinding source="resources/root.ssv">'
            '<ssd:ParameterMapping source="resources/root.ssm"/></ssd:ParameterBinding></ssd:ParameterBindings>'
            f'<ssd:Elements>{plant}<ssd:Component name="coupling" source="resources/OscillatorCoupling.fmu"/>'
            f'</ssd:Elements><ssd:Connections>{conn("Plant.x", "coupling.x1")}'
            f'{conn("Plant.v", "coupling.v1", linear(4.0, 0.01))}'
            f'{conn("coupling.force", "Plant.force", linear(1.5, -0.25))}</ssd:Connections>'
            f'{OMS_STEP.format("0.001")}</ssd:System>')
    return ssd(root, "nested")


FLAT = """
name = "nested"
[experiment]
stop = 1.0
step = 1e-3
algorithm = "jacobi"
[fmus."Plant.Inner.mass"]
fmu = "{mass}"
parameters = {{ x0 = {x0!r}, d = 0.1, k = 40.0 }}
[fmus.coupling]
fmu = "{coupling}"
parameters = {{ kc = 25.0, dc = 0.3 }}
[[connections]]
from = "coupling.force"
to = "Plant.Inner.mass.force"
factor = 1.5
offset = -0.25
[[connections]]
from = "Plant.Inner.mass.x"
to = "coupling.x1"
[[connections]]
from = "Plant.Inner.mass.v"
to = "coupling.v1"
factor = 2.0
offset = 0.01
"""


@pytest.fixture(scope="module")
def nested(tmp_path_factory, oscillator):
    d = tmp_path_factory.mktemp("nested")
    ssp = pack(d, "nested", nested_ssd(), {"resources/OscillatorMass.fmu": oscillator["mass"],
                                           "resources/OscillatorCoupling.fmu": oscillator["coupling"],
                                           "resources/root.ssv": ROOT_SSV, "resources/root.ssm": ROOT_SSM})
    flat = d / "flat.toml"
    flat.write_text(FLAT.format(mass=oscillator["mass"], coupling=oscillator["coupling"], x0=1200 * 0.001))
    return ssp, flat


def test_a_two_level_hierarchy_is_flattened_with_its_parameters(nested):
    sc = load(nested[0])
    assert list(sc.fmus) == ["Plant.Inner.mass", "coupling"]
    mass = sc.fmus["Plant.Inner.mass"]["parameters"]
    # .ssv in mm mapped by the .ssm onto x0 [m]; the root's binding beats the component's own x0 = 0.5;
    # the Plant's prefixed binding sets k; the component's own d stays
    assert mass == {"x0": 1200 * 0.001, "d": 0.1, "k": 40.0}
    assert sc.fmus["coupling"]["parameters"] == {"kc": 2 * 12.0 + 1, "dc": 0.3}
    # through two system connectors: 0.5 then 4 x + 0.01 compose to 2 x + 0.01
    assert [(tuple(c), t) for c, t in zip(sc.connections, sc.transforms)] == [
        (("coupling.force", "Plant.Inner.mass.force"), {"factor": 1.5, "offset": -0.25}),
        (("Plant.Inner.mass.x", "coupling.x1"), {}),
        (("Plant.Inner.mass.v", "coupling.v1"), {"factor": 2.0, "offset": 0.01})]
    assert sc.resolved["ssp"]["step_from"].endswith("FixedStepMaster stepSize") and sc.experiment.step == 1e-3


def test_the_hierarchy_runs_bit_for_bit_like_the_flat_toml(nested):
    ssp, flat = nested
    a, b = run(ssp), run(flat)
    equal(a, b, ["Plant.Inner.mass.x", "coupling.x", "coupling.force"])
    assert np.abs(a["Plant.Inner.mass.x"]).max() > 0.5  # it moves
    # the output names are what --set and [outputs] use
    a2, b2 = run(ssp, overrides=[("Plant.Inner.mass.k", 50.0)]), run(flat, overrides=[("Plant.Inner.mass.k", 50.0)])
    equal(a2, b2, ["Plant.Inner.mass.x"])
    assert not np.array_equal(a2["Plant.Inner.mass.x"], a["Plant.Inner.mass.x"])


def test_an_unzipped_package_runs_like_the_zip(nested, tmp_path):
    with zipfile.ZipFile(nested[0]) as z:
        z.extractall(tmp_path / "unzipped")
    equal(run(tmp_path / "unzipped"), run(nested[0]), ["coupling.x"])


# -- integer, boolean and enumeration mappings ---------------------------------------------------

def mapping(kind, pairs):
    entries = "".join(f'<ssc:MapEntry source="{s}" target="{t}"/>' for s, t in pairs)
    return f"<ssc:{kind}MappingTransformation>{entries}</ssc:{kind}MappingTransformation>"


DISCRETE_FLAT = """
[experiment]
stop = 1.0
step = 0.05
algorithm = "jacobi"
[fmus.a]
fmu = "{fmu}"
[fmus.b]
fmu = "{fmu}"
[[connections]]
from = "a.count"
to = "b.count_in"
map = [[0, 10], [1, 11]]
[[connections]]
from = "a.odd"
to = "b.odd_in"
map = [[true, false], [false, true]]
[[connections]]
from = "a.mode"
to = "b.mode_in"
map = [[1, 3], [3, 1]]
"""


def test_mapping_transformations_and_a_step_from_the_fmus(counter, tmp_path):
    root = ('<ssd:System name="root"><ssd:Elements><ssd:Component name="a" source="resources/counter.fmu"/>'
            '<ssd:Component name="b" source="resources/counter.fmu"/></ssd:Elements><ssd:Connections>'
            f'{conn("a.count", "b.count_in", mapping("Integer", [(0, 10), (1, 11)]))}'
            f'{conn("a.odd", "b.odd_in", mapping("Boolean", [("true", "false"), ("false", "true")]))}'
            f'{conn("a.mode", "b.mode_in", mapping("Enumeration", [("Off", "High"), ("High", "Off")]))}'
            "</ssd:Connections></ssd:System>")
    ssp = pack(tmp_path, "discrete", ssd(root), {"resources/counter.fmu": counter})
    sc = load(ssp)
    assert sc.transforms == [{"map": [(0, 10), (1, 11)]}, {"map": [(False, True), (True, False)]},
                             {"map": [(1, 3), (3, 1)]}]
    # no step-size annotation: the FMU's DefaultExperiment stepSize
    assert sc.experiment.step == 0.05 and "DefaultExperiment stepSize of 'a'" in sc.resolved["ssp"]["step_from"]
    flat = tmp_path / "flat.toml"
    flat.write_text(DISCRETE_FLAT.format(fmu=counter))
    a, b = run(ssp), run(flat)
    equal(a, b, a.columns[1:])
    count, seen = a["a.count"], a["b.count_seen"]
    assert set(count[:-1]) == set(range(10))
    # b saw at the start of each step what a had at the end of the one before, mapped
    assert list(seen[1:]) == [{0: 10, 1: 11}.get(int(c), int(c)) for c in count[:-1]]
    assert list(a["b.odd_seen"][1:]) == [float(not (int(c) % 2)) for c in count[:-1]]
    assert list(a["b.mode_seen"][1:]) == [{1: 3, 3: 1, 2: 2}[int(m)] for m in a["a.mode"][:-1]]


# -- units -------------------------------------------------------------------------------------------

UNITS = '<ssd:Units><ssc:Unit name="cm"><ssc:BaseUnit m="1" factor="0.01"/></ssc:Unit></ssd:Units>'


def units_ssd(cm_hop=True, suppress=False):
    """mass.x [m] -> (through a system connector in cm) -> lag.u [mm]; -0.01 lag.y [N] -> mass.force."""
    lag = '<ssd:Component name="lag" source="resources/lag.fmu"/>'
    if cm_hop:
        ports = connector("x", "input", "cm") + connector("y", "output", "N")
        lag = (f'<ssd:System name="Sensor"><ssd:Connectors>{ports}</ssd:Connectors><ssd:Elements>{lag}'
               f'</ssd:Elements><ssd:Connections>{conn("x", "lag.u")}{conn("lag.y", "y")}</ssd:Connections>'
               '</ssd:System>')
    to_lag, from_lag = ("Sensor.x", "Sensor.y") if cm_hop else ("lag.u", "lag.y")
    attrs = {"suppressUnitConversion": "true"} if suppress else {}
    root = (f'<ssd:System name="root"><ssd:Elements><ssd:Component name="mass" source="resources/mass.fmu"/>{lag}'
            f'</ssd:Elements><ssd:Connections>{conn("mass.x", to_lag, **attrs)}'
            f'{conn(from_lag, "mass.force", linear(-0.01))}</ssd:Connections>{OMS_STEP.format("0.001")}'
            '</ssd:System>')
    return ssd(root, "units", UNITS)


UNITS_FLAT = """
[experiment]
stop = 1.0
step = 1e-3
algorithm = "jacobi"
[fmus.mass]
fmu = "{mass}"
[fmus."{lag_name}"]
fmu = "{lag}"
[[connections]]
from = "mass.x"
to = "{lag_name}.u"
factor = {factor!r}
offset = 0.0
[[connections]]
from = "{lag_name}.y"
to = "mass.force"
factor = -0.01
offset = 0.0
"""


@pytest.mark.parametrize("cm_hop", [False, True])
def test_units_are_converted_along_the_path(oscillator, lag_mm, tmp_path, cm_hop):
    ssp = pack(tmp_path, "units", units_ssd(cm_hop), {"resources/mass.fmu": oscillator["mass"],
                                                      "resources/lag.fmu": lag_mm})
    sc = load(ssp)
    lag_name = "Sensor.lag" if cm_hop else "lag"
    # m -> mm, or m -> cm -> mm: each hop converts into the unit of the connector it reaches
    factor = (0.01 / 0.001) * (1.0 / 0.01) if cm_hop else 1.0 / 0.001
    assert sc.transforms[0] == {"factor": factor, "offset": 0.0} and factor == pytest.approx(1000.0, rel=1e-15)
    flat = tmp_path / "flat.toml"
    flat.write_text(UNITS_FLAT.format(mass=oscillator["mass"], lag=lag_mm, lag_name=lag_name, factor=factor))
    a, b = run(ssp), run(flat)
    equal(a, b, ["mass.x", f"{lag_name}.y"])
    # the lag follows mass.x in mm, and pushes the mass back with that many newtons
    assert np.abs(a[f"{lag_name}.y"]).max() > 100


def test_suppressed_unit_conversion_hands_the_raw_value(oscillator, lag_mm, tmp_path):
    ssp = pack(tmp_path, "raw", units_ssd(cm_hop=False, suppress=True), {"resources/mass.fmu": oscillator["mass"],
                                                                         "resources/lag.fmu": lag_mm})
    assert load(ssp).transforms[0] == {"factor": 1.0, "offset": 0.0}


def test_a_dimension_mismatch_is_exit_2(oscillator, lag_mm, tmp_path):
    text = units_ssd(cm_hop=False).replace(conn("lag.y", "mass.force", linear(-0.01)), conn("mass.x", "mass.force"))
    ssp = pack(tmp_path, "dim", text, {"resources/mass.fmu": oscillator["mass"], "resources/lag.fmu": lag_mm})
    p = subprocess.run([sys.executable, "-m", "flapcosim", "check", str(ssp)], capture_output=True, text=True)
    assert p.returncode == 2, p.stderr
    assert "System 'root'/Connection[1]: units of different dimensions: [m] -> [N]" in p.stderr, p.stderr
    assert "Traceback" not in p.stderr


# -- the step ------------------------------------------------------------------------------------

def test_no_step_anywhere_asks_for_step_and_step_is_recorded(oscillator, tmp_path):
    root = ('<ssd:System name="root"><ssd:Elements><ssd:Component name="mass" source="resources/mass.fmu"/>'
            '</ssd:Elements></ssd:System>')
    ssp = pack(tmp_path, "nostep", ssd(root, stop=0.1), {"resources/mass.fmu": oscillator["mass"]})
    cli = [sys.executable, "-m", "flapcosim", "run", str(ssp), "--out", str(tmp_path / "out"), "--quiet"]
    p = subprocess.run(cli, capture_output=True, text=True)
    assert p.returncode == 2 and "no step size" in p.stderr and "pass --step" in p.stderr, p.stderr
    p = subprocess.run(cli + ["--step", "0.01"], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    meta = json.loads((tmp_path / "out" / "run.json").read_text())
    assert meta["step"] == 0.01 and meta["scenario"]["ssp"]["step_from"] == "--step" and meta["steps_done"] == 10


# -- refusals ------------------------------------------------------------------------------------

@pytest.mark.parametrize("edit, fragment", [
    (lambda s: s.replace("</ssd:Connections>", '</ssd:Connections><ssd:SignalDictionaries>'
                         '<ssd:SignalDictionary name="d"/></ssd:SignalDictionaries>', 1),
     "System 'root'/SignalDictionaries: SSP signal dictionaries are not supported"),
    (lambda s: s.replace('<ssd:Component name="lag" source="resources/lag.fmu"/>',
                         '<ssd:Component name="lag" type="application/x-ssp-definition" source="resources/v.ssd"/>'),
     "System 'root'/Component 'lag': type 'application/x-ssp-definition' (a referenced SSD) is not supported"),
    (lambda s: s.replace('<ssd:Component name="lag" source="resources/lag.fmu"/>',
                         '<ssd:Component name="lag" implementation="ModelExchange" source="resources/lag.fmu"/>'),
     "lag.fmu: has no Model Exchange interface (it has co-simulation)"),
    (lambda s: s.replace('<ssd:Component name="mass" source="resources/mass.fmu"/>',
                         '<ssd:Component name="mass" source="resources/mass.fmu"><ssd:Connectors>'
                         '<ssd:Connector name="x" kind="inout"/></ssd:Connectors></ssd:Component>'),
     "Component 'mass'/Connector 'x': kind 'inout' is not supported"),
    (lambda s: s.replace('startConnector="y"', 'startConnector="yy"'),
     "component 'lag' has no variable 'yy' (did you mean 'y'"),
    (lambda s: s.replace('<ssc:BaseUnit m="1"', '<ssc:BaseUnit m="nan"'),
     "Units/Unit 'cm': BaseUnit exponents must be integers, factor and offset numbers"),
])
def test_what_is_not_supported_is_an_input_error_naming_the_element(oscillator, lag_mm, tmp_path, edit, fragment):
    ssp = pack(tmp_path, "bad", edit(units_ssd(cm_hop=False)), {"resources/mass.fmu": oscillator["mass"],
                                                                "resources/lag.fmu": lag_mm})
    with pytest.raises(InputError) as e:
        load(ssp)
    assert any(fragment in p and str(ssp) in p for p in e.value.problems), e.value.problems


# -- export-ssp keeps the scenario's transformations --------------------------------------------

def test_export_ssp_of_transformed_connections_runs_like_the_toml(counter, oscillator, tmp_path):
    flat = tmp_path / "flat.toml"
    flat.write_text(DISCRETE_FLAT.format(fmu=counter).replace("[fmus.a]", f"""[fmus.m]
fmu = "{oscillator['mass']}"
[fmus.c]
fmu = "{oscillator['coupling']}"
[[connections]]
from = "m.x"
to = "c.x1"
factor = 0.5
offset = 0.125
[[connections]]
from = "c.force"
to = "m.force"
[fmus.a]"""))
    out = tmp_path / "round.ssp"
    p = subprocess.run([sys.executable, "-m", "flapcosim", "export-ssp", str(flat), "--out", str(out)],
                       capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    with zipfile.ZipFile(out) as z:
        text = z.read("SystemStructure.ssd").decode()
    assert 'suppressUnitConversion="true"' in text and "ssc:BooleanMappingTransformation" in text
    a, b = run(out), run(flat)
    equal(a, b, a.columns[1:])


# -- values bound to system connectors reach what they are connected to --------------------------

SYSTEM_SSV = """<?xml version="1.0" encoding="UTF-8"?>
<ssv:ParameterSet xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues"
  xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon" version="1.0" name="top">
  <ssv:Parameters>
    <ssv:Parameter name="stiffness"><ssv:Real value="0.03" unit="kN/m"/></ssv:Parameter>
    <ssv:Parameter name="push"><ssv:Real value="2"/></ssv:Parameter>
    <ssv:Parameter name="mass.brake"><ssv:Real value="1"/></ssv:Parameter>
  </ssv:Parameters>
  <ssv:Units><ssc:Unit name="kN/m"><ssc:BaseUnit kg="1" s="-2" factor="1000"/></ssc:Unit></ssv:Units>
</ssv:ParameterSet>"""


def test_values_bound_to_system_connectors_reach_the_fmus(oscillator, tmp_path):
    root = ('<ssd:System name="root"><ssd:Connectors>'
            '<ssd:Connector name="stiffness" kind="parameter"><ssc:Real unit="N/m"/></ssd:Connector>'
            f'{connector("push", "input", "N")}</ssd:Connectors>'
            '<ssd:ParameterBindings><ssd:ParameterBinding source="resources/top.ssv"/></ssd:ParameterBindings>'
            '<ssd:Elements><ssd:Component name="mass" source="resources/mass.fmu"/></ssd:Elements>'
            f'<ssd:Connections>{conn("stiffness", "mass.k", linear(2.0))}{conn("push", "mass.force")}'
            f'</ssd:Connections>{OMS_STEP.format("0.01")}</ssd:System>')
    ssp = pack(tmp_path, "bound", ssd(root), {"resources/mass.fmu": oscillator["mass"],
                                               "resources/top.ssv": SYSTEM_SSV})
    sc = load(ssp)
    k = 2.0 * (1000.0 * 0.03)  # kN/m -> N/m, then the connection's factor
    assert sc.fmus["mass"]["parameters"] == {"k": k} and k == pytest.approx(60.0)
    assert sc.inputs == {"mass.force": {"signal": "constant", "value": 2.0}}
    # names that match nothing are ignored (SSP 1.0), and said so
    assert sc.resolved["ssp"]["ignored_parameters"] == ["System 'root'/ParameterBinding/Parameter 'mass.brake':"
                                                        " mass.brake"]
    p = subprocess.run([sys.executable, "-m", "flapcosim", "check", str(ssp)], capture_output=True, text=True)
    assert p.returncode == 0 and "warning" in p.stderr and "'mass.brake': mass.brake: matches no" in p.stderr
    flat = tmp_path / "flat.toml"
    flat.write_text(f"""
[experiment]
stop = 1.0
step = 0.01
algorithm = "jacobi"
[fmus.mass]
fmu = "{oscillator['mass']}"
parameters = {{ k = {k!r} }}
[inputs."mass.force"]
signal = "constant"
value = 2.0
""")
    equal(run(ssp), run(flat), ["mass.x", "mass.v"])


def test_libcosim_applies_an_exported_linear_transformation_like_flapcosim(oscillator, lag_mm, tmp_path):
    # libcosim reads ssc:LinearTransformation (its test data has one): the same trajectory from the
    # exported package.  Neither connection has direct feed-through, so both masters' Jacobi agree.
    flat = tmp_path / "flat.toml"
    flat.write_text(UNITS_FLAT.format(mass=oscillator["mass"], lag=lag_mm, lag_name="lag", factor=1000.0)
                    .replace("stop = 1.0", "stop = 0.1"))
    out = tmp_path / "lin.ssp"
    p = subprocess.run([sys.executable, "-m", "flapcosim", "export-ssp", str(flat), "--out", str(out)],
                       capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    spec, result = tmp_path / "spec.json", tmp_path / "libcosim.json"
    record = ["mass.x", "lag.y"]
    spec.write_text(json.dumps({"ssp": str(out), "step": 1e-3, "steps": 100, "record": record,
                                "instances": ["mass", "lag"]}))
    p = subprocess.run([sys.executable, str(Path(__file__).parent / "run_libcosim.py"), str(spec), str(result)],
                       capture_output=True, text=True, timeout=600)
    assert p.returncode == 0, p.stderr[-2000:]
    theirs, ours = json.loads(result.read_text()), run(flat)
    assert abs(ours["lag.y"]).max() > 100  # the transformation is in play: the lag sees mm
    for k in record:
        assert np.max(np.abs(np.array(theirs[k]) - ours[k][1:])) <= 1e-12 * np.abs(ours[k]).max(), k
