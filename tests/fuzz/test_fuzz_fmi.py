"""Random FMI call sequences and values on EMA.fmu and Linkage.fmu, in fmpy (property-based, hypothesis).

The sequences run in a child process (fmi_driver.py), so a crash is a failed test and not a dead
pytest, and a hang is caught by a timeout.  Out-of-order calls, non-finite inputs mid-run, zero,
negative and non-finite step sizes, steps past the stop time and sets after fmi2Terminate must
come back refused with a logged reason: fmi2Discard from fmi2DoStep.  A refused set is a logged
error and the value is ignored: pythonfmu 0.7 has no fmi2Error, and the fmi2Fatal of an exception
costs references that crash the host after a few calls (what this test found first).
Fixed seed (derandomize) and example counts that fit CI; the counts are in docs/reliability.md.
"""

import json
import math
import select
import subprocess
import sys
import tempfile
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

DRIVER = Path(__file__).with_name("fmi_driver.py")
EXAMPLES = {"EMA": 80, "Linkage": 80}
TIMEOUT = 60.0  # s for one sequence: a hang

HOSTILE = [math.nan, math.inf, -math.inf, 0.0, -0.0, -1.0, 1e308, -1e308, 5e-324, 1e10]
steps = st.one_of(st.floats(1e-6, 2e-3), st.sampled_from([0.0, -0.0, -1e-4, math.nan, math.inf, -math.inf,
                                                          1e308, 5e-324]))
values = st.one_of(st.floats(-1e3, 1e3), st.sampled_from(HOSTILE))
times = st.one_of(st.just("now"), st.sampled_from([0.0, -1.0, math.nan, math.inf, 1e10, 1e300]))
stops = st.sampled_from([1e-3, 1e-2, None])

call = st.one_of(
    st.tuples(st.just("setupExperiment"), st.sampled_from([0.0, 0.0, -1.0]), stops),
    st.tuples(st.just("enterInitializationMode")),
    st.tuples(st.just("exitInitializationMode")),
    st.tuples(st.just("setReal"), st.integers(0, 10**6), values),
    st.tuples(st.just("getReal"), st.integers(0, 10**6)),
    st.tuples(st.just("doStep"), times, steps),
    st.tuples(st.just("doStep"), st.just("now"), st.floats(1e-5, 1e-3)),
    st.tuples(st.just("terminate")),
    st.tuples(st.just("reset")),
    st.tuples(st.just("getFMUstate")),
    st.tuples(st.just("setFMUstate")),
)
# half the sequences start the way a master does, so that the stepping state is reached often
START = [("setupExperiment", 0.0, 1e-2), ("enterInitializationMode",), ("exitInitializationMode",)]
sequences = st.tuples(st.booleans(), st.lists(call, max_size=25)).map(
    lambda x: (START if x[0] else []) + x[1])


class Driver:
    def __init__(self, fmu: Path):
        self.fmu = fmu
        self.proc = None

    def start(self):
        self.log = tempfile.TemporaryFile(mode="w+")
        self.history = []  # the sequences this process ran: a crash may need the ones before it
        self.proc = subprocess.Popen([sys.executable, "-X", "faulthandler", str(DRIVER), str(self.fmu)],
                                     stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=self.log, text=True)
        self.variables = json.loads(self._line(TIMEOUT * 4))["variables"]  # the first start compiles

    def _line(self, timeout):
        ready, _, _ = select.select([self.proc.stdout], [], [], timeout)
        if not ready:
            self.proc.kill()
            self.proc.wait()
            self.proc = None
            raise AssertionError(f"the host hung (no answer in {timeout:g} s)")
        line = self.proc.stdout.readline()
        if not line:
            code = self.proc.wait()
            self.proc = None
            self.log.seek(0)
            Path(tempfile.gettempdir(), f"fmi-fuzz-{self.fmu.stem}-crash.json").write_text(json.dumps(self.history))
            raise AssertionError(f"the host process died (exit code {code}) after {len(self.history)} sequences "
                                 f"(in {tempfile.gettempdir()}/fmi-fuzz-{self.fmu.stem}-crash.json): "
                                 f"{self.log.read()[-3000:]}")
        return line

    def run(self, seq):
        if self.proc is None:
            self.start()
        self.history.append(seq)
        self.proc.stdin.write(json.dumps(seq) + "\n")
        self.proc.stdin.flush()
        results = json.loads(self._line(TIMEOUT))
        if any(status == 4 for status, _ in results):
            # an exception reached pythonfmu (fmi2Fatal: a parameter the FMU refuses at
            # initialisation); pythonfmu 0.7 can crash the process some calls after those
            # (docs/reliability.md), so the next sequence gets a new one
            self.close()
            self.proc = None
        return results

    def close(self):
        if self.proc is not None:
            self.proc.stdin.close()
            self.proc.wait(timeout=60)


def resolve_times(seq):
    """'now' is the time the FMU has reached (the previous step's end), as a master would pass."""
    now, out = 0.0, []
    for c in seq:
        if c[0] == "setupExperiment":
            now = c[1]
        if c[0] == "doStep":
            c = ("doStep", now if c[1] == "now" else c[1], c[2])
        out.append(list(c))
        if c[0] == "doStep":
            now = c[1] + c[2]  # a refused step leaves the time; the model below allows for both
    return out


def expected_refusal(state: dict, c) -> str | None:
    """Why this call must not return OK/Warning in this state, or None (then any status goes)."""
    name = c[0]
    if name == "doStep":
        t, h = c[1], c[2]
        if state["phase"] != "stepping":
            return f"doStep in the {state['phase']} state"
        if not (math.isfinite(h) and 0 < h <= 1e3) or not math.isfinite(t):
            return "a zero, negative, non-finite or endless step"
        if t + h > state["stop"] + 1e-6 * max(1.0, abs(state["stop"])):
            return "a step past the stop time"
        if state["nan_input"]:
            return "a non-finite input"
    return None


def refused_set(state: dict, c, variables) -> bool:
    """A set the FMU must refuse with a logged error (the value is ignored)."""
    if c[0] != "setReal":
        return False
    v = variables[c[1] % len(variables)]
    return (state["phase"] == "terminated" or v[1] not in ("parameter", "input")
            or (state["phase"] == "stepping" and v[1] == "parameter"))


LIFE_CYCLE = {"setupExperiment": ("instantiated", None), "enterInitializationMode": ("instantiated", "initialization"),
              "exitInitializationMode": ("initialization", "stepping")}


def out_of_order(state: dict, c) -> bool:
    """A life-cycle call the FMU must ignore with a logged error (FMI 2.0 CS state machine)."""
    return c[0] in LIFE_CYCLE and state["phase"] != LIFE_CYCLE[c[0]][0]


def advance(state: dict, c, variables, status):
    name = c[0]
    if out_of_order(state, c) or status >= 3:  # ignored, or failed (a parameter the FMU refuses)
        return
    if name == "setupExperiment":
        state["stop"] = math.inf if c[2] is None else c[2]
    elif name in LIFE_CYCLE:
        state["phase"] = LIFE_CYCLE[name][1]
    elif name == "terminate":
        state["phase"] = "terminated"
    elif name == "reset":
        state.update(phase="instantiated", stop=math.inf, nan_input=False)
    elif name == "setReal" and status <= 1:
        v = variables[c[1] % len(variables)]
        if v[1] == "input":
            state["nan_input"] = not math.isfinite(c[2])
    elif name == "setFMUstate" and status <= 1:
        state["nan_input"] = False  # unknown: the saved state's inputs; the check is skipped


@pytest.fixture(scope="module", params=["EMA", "Linkage"])
def driver(request, project_fmu):
    d = Driver(project_fmu(request.param))
    yield request.param, d
    d.close()


def test_random_fmi_call_sequences_get_a_status_and_a_reason_never_a_crash_or_hang(driver):
    ident, d = driver
    examples = []

    @settings(max_examples=EXAMPLES[ident], derandomize=True, deadline=None, database=None,
              suppress_health_check=list(HealthCheck))
    @given(sequences)
    def check(seq):
        seq = resolve_times(seq)
        results = d.run(seq)
        examples.append(len(seq))
        state = {"phase": "instantiated", "stop": math.inf, "nan_input": False}
        for c, (status, log) in zip(seq, results):
            assert status in (0, 1, 2, 3, 4), (c, status)
            if status > 1:
                assert log and all(m.strip() for m in log), f"{c}: status {status} without a logged reason"
            why = expected_refusal(state, c)
            if why and not (c[0] == "doStep" and why == "a non-finite input" and state.get("restored")):
                assert status >= 2, f"{c}: {why} returned status {status}"
            if out_of_order(state, c):
                assert log and "ignored" in log[-1], f"{c} in the {state['phase']} state: no reason logged"
            if refused_set(state, c, d.variables):
                assert log and ("cannot be set" in log[-1] or "refused" in log[-1]), \
                    f"{c} in the {state['phase']} state: no reason logged"
                status = 3  # the value was ignored
            advance(state, c, d.variables, status)
            state["restored"] = state.get("restored") or c[0] == "setFMUstate"

    check()
    assert len(examples) >= EXAMPLES[ident]  # the budget was spent on sequences, none skipped
