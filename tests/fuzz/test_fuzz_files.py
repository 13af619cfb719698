"""Hostile scenario, sweep and SSP files (property-based, hypothesis): every mutation of a valid
file ends with exit 0, 1 or 2 and one-line messages, never an internal error or a traceback.

Mutations: wrong types, missing and unknown keys, NaN / inf / huge / negative / zero numbers,
unicode, deep nesting, cyclic and missing `extends`, truncated or corrupted zips, malformed XML.
The CLI runs in this process (`flapcosim.cli.main`) for speed; test_cli_in_a_real_process runs a
few of the same files through `python -m flapcosim`.  Fixed seed (derandomize), example counts
that fit CI (docs/reliability.md has them and what they found).
"""

import contextlib
import io
import math
import random
import re
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from flapcosim.cli import main
from flapcosim.cosim.errors import FlapcosimError

EXAMPLES = {"scenario": 150, "sweep": 60, "ssp": 100}
SETTINGS = dict(derandomize=True, deadline=None, database=None, suppress_health_check=list(HealthCheck))

BASE = {
    "name": "fuzz",
    "experiment": {"start": 0.0, "stop": 0.02, "step": 1e-3, "algorithm": "jacobi", "extrapolation": 1,
                   "output_interval": 2e-3},
    "fmus": {"mass": {"fmu": "OscillatorMass", "parameters": {"x0": 0.5, "k": 40.0}},
             "coupling": {"fmu": "OscillatorCoupling"}},
    "connections": [{"from": "mass.x", "to": "coupling.x1"}, {"from": "mass.v", "to": "coupling.v1"},
                    {"from": "coupling.force", "to": "mass.force"}],
    "outputs": {"variables": ["mass.x", "coupling.force"]},
}
SWEEP = {"mode": "grid", "parameters": {"coupling.kc": [10.0, 40.0], "mass.x0": [0.5]},
         "metrics": {"amp": "amplitude(mass.x)", "peak": "peak(coupling.force, last=0.01)"}}


# -- a TOML writer for the mutated data (any value the mutations make, NaN and inf included) ----------

def toml_str(s: str) -> str:
    out = []
    for c in s:
        if c in '"\\':
            out.append("\\" + c)
        elif ord(c) < 0x20 or ord(c) == 0x7F:
            out.append(f"\\u{ord(c):04x}")
        else:
            out.append(c)
    return '"' + "".join(out) + '"'


class Deep:
    """A value nested `depth` tables deep, written straight as TOML text (deeper than Python's recursion)."""

    def __init__(self, depth: int):
        self.depth = depth

    def __repr__(self):
        return f"Deep({self.depth})"


def toml_value(v) -> str:
    if isinstance(v, Deep):
        return "{a = " * v.depth + "1" + "}" * v.depth
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        return "nan" if math.isnan(v) else ("inf" if v > 0 else "-inf") if math.isinf(v) else repr(v)
    if isinstance(v, str):
        return toml_str(v)
    if isinstance(v, list):
        return "[" + ", ".join(toml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{toml_str(k)} = {toml_value(x)}" for k, x in v.items()) + "}"
    raise TypeError(type(v))


def dump(data: dict) -> str:
    return "".join(f"{toml_str(k)} = {toml_value(v)}\n" for k, v in data.items())


# -- mutations --------------------------------------------------------------------------------------------

text = st.text(st.characters(blacklist_categories=("Cs",)), max_size=12)
numbers = st.one_of(st.sampled_from([math.nan, math.inf, -math.inf, 0.0, -0.0, -1.0, 1e308, -1e-308, 5e-324,
                                     0, -1, 10**18, 1e-300, 1e300]), st.floats(allow_nan=True), st.integers())


leaf = st.one_of(numbers, text, st.booleans(), st.sampled_from(["", "mass.x", "coupling.force", "EMA/x.fmu",
                                                               "gauss-seidel", "é→𝄞", "\u202e", "a.b.c"]))
hostile = st.one_of(leaf, st.lists(leaf, max_size=4), st.dictionaries(text, leaf, max_size=3),
                    st.sampled_from([5, 50, 500, 5000]).map(Deep), st.builds(lambda: [[[[]]]]))


def paths(node, prefix=()):
    yield prefix
    if isinstance(node, dict):
        for k, v in node.items():
            yield from paths(v, prefix + (k,))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            yield from paths(v, prefix + (i,))


def mutate(data, draw, n_max=4):
    """Apply 1..n_max random edits (replace, delete, add an unknown key) at random places."""
    import copy

    data = copy.deepcopy(data)
    for _ in range(draw(st.integers(1, n_max))):
        targets = [p for p in paths(data) if p]
        path = draw(st.sampled_from(targets))
        parent = data
        for p in path[:-1]:
            parent = parent[p]
        op = draw(st.sampled_from(["replace", "replace", "delete", "add"]))
        if op == "replace":
            parent[path[-1]] = draw(hostile)
        elif op == "delete":
            del parent[path[-1]]
        elif isinstance(parent, dict):
            parent[draw(text)] = draw(hostile)
        else:
            parent.append(draw(hostile))
    return data


def text_edit(s: str, draw) -> str:
    """A raw edit of the file's text: truncate it, or insert or replace characters."""
    i = draw(st.integers(0, len(s)))
    op = draw(st.sampled_from(["truncate", "insert", "replace"]))
    if op == "truncate":
        return s[:i]
    ins = draw(st.one_of(text, st.sampled_from(["[", "]]", "=", '"', "\n[experiment]\n", "<", "&", "\x00"])))
    return s[:i] + ins + s[i + (op == "replace"):]


# -- the property ---------------------------------------------------------------------------------------

# the CLI's voice: errors, and the notes and warnings of errors.say (an SSP name that matches nothing
# is ignored with a warning, as SSP 1.0 says)
ONE_LINE = re.compile(r"flapcosim: (error: |warning: |note: |simulation failed: |interrupted|sweep point )")


def cli(*args) -> tuple[int, str]:
    err, out = io.StringIO(), io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(out):
        code = main([str(a) for a in args])
    return code, err.getvalue()


def assert_clean(code: int, err: str, what: str):
    assert code in (0, 1, 2), f"{what}: exit {code}: {err}"
    assert "internal error" not in err and "Traceback" not in err, f"{what}: {err}"
    for line in err.splitlines():
        if not line.startswith("["):  # FMU log lines: [instance] status category: message
            assert ONE_LINE.match(line), f"{what}: not a one-line message: {line!r}"
    if code:
        assert err.strip(), f"{what}: exit {code} without a message"


def small_enough(path: Path, limit=100) -> bool:
    """Whether `run` on it is quick: at most `limit` macro steps (the mutations make some runs endless)."""
    from flapcosim.cosim.scenario_files import load

    try:
        return load(path).experiment.n_steps <= limit
    except FlapcosimError:
        return True  # refused before it runs
    except Exception:
        return False  # the CLI check below reports it as the bug it is


def run_and_check(path: Path, out: Path):
    code, err = cli("check", path)
    assert_clean(code, err, f"check {path.read_text(errors='replace')[:2000]!r}")
    if small_enough(path):
        code, err = cli("run", path, "--out", out, "--quiet")
        assert_clean(code, err, f"run {path.read_text(errors='replace')[:2000]!r}")


@pytest.fixture(scope="module")
def work(tmp_path_factory, oscillator_fmus):
    return tmp_path_factory.mktemp("fuzz")


@pytest.fixture(scope="module")
def oscillator_fmus(project_fmu):
    return project_fmu("OscillatorMass"), project_fmu("OscillatorCoupling")


def test_base_files_are_valid(work):
    (work / "base.toml").write_text(dump(BASE))
    assert cli("run", work / "base.toml", "--out", work / "out", "--quiet") == (0, "")
    (work / "sweep.toml").write_text(dump({**BASE, "sweep": SWEEP}))
    assert cli("sweep", work / "sweep.toml", "--workers", 1, "--out", work / "sout", "--quiet") == (0, "")


def test_mutated_scenarios(work):
    seen = []

    @settings(max_examples=EXAMPLES["scenario"], **SETTINGS)
    @given(st.data())
    def check(data):
        seen.append(1)
        path = work / "s.toml"
        mutated = mutate(BASE, data.draw)
        body = dump(mutated)
        kind = data.draw(st.sampled_from(["data", "data", "text", "extends"]))
        if kind == "text":
            body = text_edit(body, data.draw)
        elif kind == "extends":  # a base file, and extends that is missing, cyclic, or of the wrong type
            (work / "base2.toml").write_text(dump(mutated) + data.draw(st.sampled_from(
                ['', 'extends = "s.toml"\n', 'extends = "base2.toml"\n'])))
            body = "extends = " + toml_value(data.draw(st.one_of(
                st.sampled_from(["base2.toml", "missing.toml", "s.toml", ".", "/", "/dev/null"]), hostile))) + "\n"
            body += dump(data.draw(st.sampled_from([{}, {"name": "child"}, {"experiment": {"stop": 0.01}}])))
        path.write_text(body)
        run_and_check(path, work / "out")

    check()
    assert len(seen) >= EXAMPLES["scenario"]  # the budget was spent on examples, none skipped


def test_mutated_sweep_files(work):
    from flapcosim.sweeps.file import load_sweep

    seen = []

    @settings(max_examples=EXAMPLES["sweep"], **SETTINGS)
    @given(st.data())
    def check(data):
        seen.append(1)
        path = work / "sw.toml"
        mutated = mutate({**BASE, "sweep": SWEEP}, data.draw)
        body = dump(mutated)
        if data.draw(st.booleans()):
            body = text_edit(body, data.draw)
        path.write_text(body)
        try:
            sweep = load_sweep(path)
            quick = len(sweep.points) <= 4 and all(
                p.data.get("experiment", {}).get("stop", 1) <= 0.1 for p in sweep.points) and small_enough(path)
        except FlapcosimError:
            quick = True  # the CLI stops at the same error
        if quick:
            code, err = cli("sweep", path, "--workers", 1, "--out", work / "sout", "--quiet")
            assert_clean(code, err, f"sweep {body[:2000]!r}")

    check()
    assert len(seen) >= EXAMPLES["sweep"]


@pytest.fixture(scope="module")
def ssp_package(work):
    scenario = work / "for_ssp.toml"
    scenario.write_text(dump({**BASE, "experiment": {**BASE["experiment"], "extrapolation": 0}}))  # SSP holds
    package = work / "base.ssp"
    assert cli("export-ssp", scenario, "--out", package)[0] == 0
    assert cli("check", package)[0] == 0
    return package


def test_mutated_ssp_packages(work, ssp_package):
    members = {}
    with zipfile.ZipFile(ssp_package) as z:
        for name in z.namelist():
            members[name] = z.read(name)
    ssd = members["SystemStructure.ssd"].decode()
    raw = ssp_package.read_bytes()

    seen = []

    @settings(max_examples=EXAMPLES["ssp"], **SETTINGS)
    @given(st.data())
    def check(data):
        seen.append(1)
        path = work / "m.ssp"
        kind = data.draw(st.sampled_from(["xml", "xml", "attribute", "truncate", "bytes", "member"]))
        if kind == "truncate":
            path.write_bytes(raw[:data.draw(st.integers(0, len(raw)))])
        elif kind == "bytes":
            b = bytearray(raw)
            rnd = random.Random(data.draw(st.integers(0, 2**32)))
            for _ in range(data.draw(st.integers(1, 20))):
                b[rnd.randrange(len(b))] = rnd.randrange(256)
            path.write_bytes(bytes(b))
        else:
            files = dict(members)
            if kind == "xml":
                files["SystemStructure.ssd"] = text_edit(ssd, data.draw).encode("utf-8", "surrogatepass")
            elif kind == "attribute":  # a value, a name or a unit replaced by something hostile
                attrs = list(re.finditer(r'="([^"]*)"', ssd))
                m = data.draw(st.sampled_from(attrs))
                new = data.draw(st.one_of(st.sampled_from(["nan", "inf", "-inf", "1e999", "-1", "0", "", "1e-320",
                                                           "true", "x", "é𝄞", "../../etc/passwd", "/abs"]), text))
                new = new.replace("&", "&amp;").replace('"', "&quot;").replace("<", "&lt;")
                files["SystemStructure.ssd"] = (ssd[:m.start(1)] + new + ssd[m.end(1):]).encode()
            else:  # a member missing, or replaced by garbage
                victim = data.draw(st.sampled_from(sorted(files)))
                if data.draw(st.booleans()):
                    del files[victim]
                else:
                    files[victim] = data.draw(st.binary(max_size=64))
            with zipfile.ZipFile(path, "w") as z:
                for name, blob in files.items():
                    z.writestr(name, blob)
        code, err = cli("check", path)
        assert_clean(code, err, f"check {kind} SSP")

    check()
    assert len(seen) >= EXAMPLES["ssp"]


def test_cli_in_a_real_process(work, ssp_package):
    """The same kinds of file through `python -m flapcosim`: nothing differs outside pytest."""
    cases = {
        "nan.toml": dump({**BASE, "experiment": {**BASE["experiment"], "stop": math.nan}}),
        "deep.toml": dump({**BASE, "fmus": Deep(5000)}),
        "cyclic.toml": 'extends = "cyclic.toml"\n',
        "unicode.toml": dump({**BASE, "fmus": {"é→𝄞\u202e": {"fmu": "é.fmu"}}}),
        "truncated.ssp": ssp_package.read_bytes()[:1000],
    }
    for name, body in cases.items():
        path = work / name
        path.write_bytes(body if isinstance(body, bytes) else body.encode())
        p = subprocess.run([sys.executable, "-m", "flapcosim", "check", str(path)], capture_output=True,
                           text=True, timeout=120)
        assert p.returncode == 2, (name, p.stderr)
        assert len(p.stderr.splitlines()) >= 1 and all(ONE_LINE.match(x) for x in p.stderr.splitlines()), \
            (name, p.stderr)
