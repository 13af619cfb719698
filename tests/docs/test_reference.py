"""docs/reference.md against the code: every flag of every verb, every key of every file the master reads,
and every top-level key of a real run.json is in the reference's tables, and the tables name nothing
the code does not accept.

Each table of the reference follows a marker, `<!-- flags: VERB -->` or `<!-- keys: NAME -->`; its
rows' first column starts with the flag or key in backticks.  A verb the parser has without a table,
or a marked table this test does not know, fails: a new verb or key set gets a table and a line here.
"""

from __future__ import annotations

import argparse
import ast
import json
import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
REFERENCE = ROOT / "docs" / "reference.md"
_MARKER = re.compile(r"^<!--\s*(flags|keys|signals|distributions)(?::\s*(\S+))?\s*-->\s*$")


def tables() -> dict[tuple[str, str | None], list[list[str]]]:
    """(kind, name) -> the rows (cells) of the table after each marker, the header and rule left out."""
    out, lines = {}, REFERENCE.read_text().splitlines()
    for i, line in enumerate(lines):
        m = _MARKER.match(line.strip())
        if not m:
            continue
        key = (m.group(1), m.group(2))
        assert key not in out, f"docs/reference.md: two tables marked {key}"
        rows = []
        for row in lines[i + 3:]:  # marker, header, |---|
            if not row.startswith("|"):
                break
            rows.append([c.strip() for c in row.strip().strip("|").split("|")])
        assert rows, f"docs/reference.md: the table after line {i + 1} ({line.strip()}) has no rows"
        out[key] = rows
    return out


def first_names(rows) -> set[str]:
    """The flag or key each row documents: the first word in backticks of its first cell (`--out DIR` ->
    --out); a cell may document several (`steps_done`, `steps_total`)."""
    names = set()
    for row in rows:
        found = re.findall(r"`([^`]+)`", row[0])
        assert found, f"docs/reference.md: a row without a `name` in its first cell: {row}"
        names.update(f.split()[0] for f in found)
    return names


def backticked(cell: str) -> set[str]:
    return {f.split()[0] for f in re.findall(r"`([^`]+)`", cell)}


def same(documented: set, code: set, what: str):
    missing, stale = sorted(code - documented), sorted(documented - code)
    assert not missing and not stale, (
        f"docs/reference.md, {what}: not documented {missing}; documented but not in the code {stale}")


# --- commands -----------------------------------------------------------------------------------------

def _flags(parser: argparse.ArgumentParser) -> set[str]:
    out = set()
    for a in parser._actions:
        if isinstance(a, (argparse._HelpAction, argparse._SubParsersAction)):
            continue
        longs = [o for o in a.option_strings if o.startswith("--")]
        out.add(longs[0] if longs else a.option_strings[0] if a.option_strings else a.dest)
    return out


def test_every_flag_of_every_verb_is_in_the_reference():
    from flapcosim.cli import build_parser

    parser = build_parser()
    docs = {name: first_names(rows) for (kind, name), rows in tables().items() if kind == "flags"}
    verbs = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction)).choices
    undocumented = sorted(set(verbs) - set(docs))
    assert not undocumented, f"docs/reference.md has no `<!-- flags: VERB -->` table for {undocumented}"
    same(docs.pop("flapcosim"), _flags(parser), "flapcosim's own flags")
    for verb, sub in verbs.items():
        same(docs.pop(verb), _flags(sub), f"flapcosim {verb}")
    assert not docs, f"docs/reference.md documents verbs the command does not have: {sorted(docs)}"


def test_version_flag_prints_the_installed_version():
    from importlib.metadata import version

    script = Path(sys.executable).parent / "flapcosim"  # the console script pip installed
    p = subprocess.run([str(script), "--version"], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    assert p.stdout.strip() == f"flapcosim {version('flapcosim')}"


# --- file keys ---------------------------------------------------------------------------------------

def _lifefile_keys() -> dict[str, set[str]]:
    """The keys master/life/lifefile.py accepts, read from its source: `set(X) - {...}` (the keys it allows
    in a table) and `m.get("...")` (the mission's keys) in load_life and _phase."""
    import flapcosim.life.lifefile as lifefile

    tree = ast.parse(Path(lifefile.__file__).read_text())
    funcs = {f.name: f for f in ast.walk(tree) if isinstance(f, ast.FunctionDef)}

    def allowed(func: str, var: str) -> set[str]:
        for node in ast.walk(funcs.get(func) or ast.Module(body=[], type_ignores=[])):
            if (isinstance(node, ast.BinOp) and isinstance(node.op, ast.Sub) and isinstance(node.left, ast.Call)
                    and getattr(node.left.func, "id", None) == "set" and isinstance(node.right, ast.Set)
                    and getattr(node.left.args[0], "id", None) == var):
                return {e.value for e in node.right.elts}
        return set()  # none in this form: the named sets below must give the keys

    def got(func: str, var: str) -> set[str]:
        keys = set()
        for node in ast.walk(funcs.get(func) or ast.Module(body=[], type_ignores=[])):
            if (isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute) and node.func.attr == "get"
                    and getattr(node.func.value, "id", None) == var and node.args
                    and isinstance(node.args[0], ast.Constant)):
                keys.add(node.args[0].value)
        return keys

    found = {"life": allowed("load_life", "data"), "life-mission": got("load_life", "m"),
             "life-phase": allowed("_phase", "p")}
    # named key sets, where lifefile.py has them, are the code's own word
    for table, name in (("life", "TOP_KEYS"), ("life-mission", "MISSION_KEYS"), ("life-phase", "PHASE_KEYS")):
        if isinstance(getattr(lifefile, name, None), (set, frozenset, tuple, list)):
            found[table] = set(getattr(lifefile, name))
        assert found[table], f"master/life/lifefile.py: its {table} keys not found: name them {name} (a set)"
    return found


def code_key_sets() -> dict[str, set[str]]:
    from flapcosim.calibrate import problem
    from flapcosim.cosim import interface, scenario
    from flapcosim.duty import dutyfile
    from flapcosim.sweeps import file as sweep_file
    from flapcosim.sweeps import metrics, uncertain

    return {
        "scenario": scenario.TOP_KEYS | scenario.EXTENSION_KEYS,
        "experiment": scenario.EXPERIMENT_KEYS,
        "fmus": scenario.FMU_KEYS,
        "connections": scenario.CONNECTION_KEYS,
        "outputs": scenario.OUTPUT_KEYS,
        "interface-instance": interface.INSTANCE_KEYS,
        "interface-variable": interface.VARIABLE_KEYS,
        "sweep": sweep_file.SWEEP_KEYS,
        "reductions": set(metrics.REDUCTIONS),
        "metric-keywords": set(sweep_file.METRIC_KEYWORDS),
        "uncertain": uncertain.SETTINGS,
        "calibrate": problem.TOP_KEYS,
        "calibrate-free": problem.FREE_KEYS,
        "calibrate-target": set().union(*problem.TARGET_KEYS.values()),
        "calibrate-optimizer": problem.OPTIMIZER_KEYS,
        **_lifefile_keys(),
        "duty": dutyfile.TOP_KEYS,
        "duty-heating": dutyfile.HEATING_KEYS,
        "duty-energy": dutyfile.ENERGY_KEYS,
    }


def test_every_key_set_of_the_code_is_a_table_of_the_reference():
    code = code_key_sets()
    docs = {name: rows for (kind, name), rows in tables().items() if kind == "keys" and name != "run.json"}
    assert not set(code) - set(docs), f"docs/reference.md has no `<!-- keys: NAME -->` table for {sorted(set(code) - set(docs))}"
    assert not set(docs) - set(code), f"docs/reference.md: tables this test does not check: {sorted(set(docs) - set(code))}"
    for name, keys in code.items():
        same(first_names(docs[name]), set(keys), f"the `{name}` table")


def test_each_calibration_target_kind_lists_its_keys():
    from flapcosim.calibrate import problem

    rows = tables()[("keys", "calibrate-target")]
    for kind, keys in problem.TARGET_KEYS.items():
        documented = {first_names([r]).pop() for r in rows
                      if r[1] == "all" or kind in {k.strip() for k in r[1].split(",")}}
        same(documented, keys, f"calibration targets of kind {kind!r}")


def test_signals_and_distributions_with_their_fields():
    from flapcosim.cosim.signals import REQUIRED, SIGNAL_FIELDS
    from flapcosim.sweeps.uncertain import DISTRIBUTIONS

    t = tables()
    signals = {first_names([r]).pop(): r for r in t[("signals", None)]}
    same(set(signals), set(SIGNAL_FIELDS), "the signals")
    for kind, fields in SIGNAL_FIELDS.items():
        same(backticked(signals[kind][1]), set(fields), f"the fields of a {kind} signal")
        optional = {f for f in fields if f not in REQUIRED[kind]}
        shown = {f for f in fields if re.search(rf"`{f}`[^,]*\([-0-9\"]", signals[kind][1])}
        same(shown, optional, f"the fields of a {kind} signal with a default shown in parentheses")
    dists = {first_names([r]).pop(): r for r in t[("distributions", None)]}
    same(set(dists), set(DISTRIBUTIONS), "the distributions")
    for kind, (required, optional) in DISTRIBUTIONS.items():
        same(backticked(dists[kind][1]), set(required) | set(optional), f"the fields of a {kind} distribution")


def test_run_json_keys_of_a_real_run_are_documented(tmp_path):
    out = tmp_path / "run"
    p = subprocess.run([sys.executable, "-m", "flapcosim", "run", str(ROOT / "scenarios" / "demo" / "two_mass.toml"), "--stop-time", "0.1",
                        "--out", str(out), "--quiet"], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    run = json.loads((out / "run.json").read_text())
    documented = first_names(tables()[("keys", "run.json")])
    missing = sorted(set(run) - documented)
    assert not missing, f"docs/reference.md, run.json: keys a run writes and the page does not name: {missing}"
    stats = backticked(next(r for r in tables()[("keys", "run.json")] if "`step_statistics`" in r[0])[1])
    same(stats, set(run["step_statistics"]), "run.json's step_statistics")


def test_exit_codes_table_names_the_codes_of_the_errors():
    """The exit codes the reference lists are those of the error classes and the signal handling."""
    from flapcosim.cosim import errors

    text = REFERENCE.read_text()
    body = text.split("### Exit codes", 1)[1].split("\n## ", 1)[0]
    codes = set(re.findall(r"^\| ([0-9 /]+) \|", body, re.M))
    documented = {int(c) for row in codes for c in row.split("/")}
    code = {errors.FlapcosimError.exit_code, errors.InputError.exit_code, errors.SimulationError.exit_code,
            errors.Terminated.exit_code, 128 + 2, 128 + 15}
    same(documented, code, "the exit codes")
