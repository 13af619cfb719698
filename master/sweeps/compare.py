"""`flapcosim compare`: a sweep's or a report's metrics against stored reference values (a CI gate).

Reference (and report metrics) format, JSON:

    {
      "name": "ci_reference",             # the JUnit test suite's name (default: the file's stem)
      "rtol": 1e-9, "atol": 0.0,           # default tolerances (default rtol 1e-6, atol 0)
      "points": [
        {"id": "p000",
         "parameters": {"mass.x0": 0.5},   # optional: must equal the compared point's values
         "metrics": {"x1_amplitude": 0.4656,
                     "force_peak": {"value": 5.0, "rtol": 1e-3}}}   # per-metric tolerance
      ]
    }

A value passes when |actual - reference| <= atol + rtol * |reference| (NaN equals
NaN).  --rtol replaces the file's default rtol, not the per-metric ones.  What is
compared: a sweep folder (its summary.csv), a JSON file in the format above,
or a JSON array of flat records such as a report's paper_tables.json (the id is
a record's "id", else its text fields joined with " | "; its numbers are the
metrics).  `--write` stores the results as a reference instead.  Exit 0: every
metric within tolerance; 1: any metric out of tolerance, missing, or its point
failed; 2: bad input.
"""

from __future__ import annotations

import csv
import json
import math
import sys
from dataclasses import dataclass
from pathlib import Path
from xml.etree import ElementTree as ET

from ..cosim.errors import InputError

DEFAULT_RTOL = 1e-6


def add_arguments(p) -> None:
    p.add_argument("results", metavar="DIR", help="a sweep folder (summary.csv) or a JSON file of metric records")
    p.add_argument("--against", required=True, metavar="REFERENCE.json", help="the stored reference values")
    p.add_argument("--rtol", type=float, help=f"relative tolerance (default: the reference's, else {DEFAULT_RTOL:g})")
    p.add_argument("--atol", type=float, help="absolute tolerance (default: the reference's, else 0)")
    p.add_argument("--junit", metavar="FILE.xml", help="write a JUnit XML report: one testcase per metric per point")
    p.add_argument("--write", action="store_true", help="write DIR's results as the reference instead of comparing")
    p.add_argument("--quiet", action="store_true", help="print failures only")


@dataclass
class Record:
    id: str
    status: str
    message: str
    values: dict  # column -> value (parameters and metrics)


@dataclass
class Case:
    point: str
    metric: str
    failure: str | None  # None: passed


# -- reading --------------------------------------------------------------------------------------------

def _is_number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _flat_records(path: Path, rows: list) -> dict:
    """A JSON array of flat records (a report's paper_tables.json) as points: the id is the
    record's "id", else its text fields joined with " | "; its numbers are the metrics."""
    points, seen = [], set()
    for i, r in enumerate(rows):
        if not isinstance(r, dict):
            raise InputError(f"{path}: [{i}]: expected a record (a JSON object)")
        pid = r["id"] if isinstance(r.get("id"), str) else " | ".join(v for v in r.values() if isinstance(v, str))
        if pid in seen:
            raise InputError(f"{path}: [{i}]: a second record {pid!r}")
        seen.add(pid)
        points.append({"id": pid, "status": r.get("status", "ok"), "message": r.get("message", ""),
                       "metrics": {k: v for k, v in r.items() if _is_number(v)}})
    return {"points": points}


def _read_json(path: Path) -> dict:
    try:
        data = json.loads(path.read_text())
    except FileNotFoundError:
        raise InputError(f"{path}: no such file") from None
    except json.JSONDecodeError as e:
        raise InputError(f"{path}: malformed JSON: {e}") from None
    if isinstance(data, list):
        data = _flat_records(path, data)
    if not isinstance(data, dict) or not isinstance(data.get("points"), list):
        raise InputError(f"{path}: points: expected {{\"points\": [{{\"id\": ..., \"metrics\": {{...}}}}, ...]}}")
    for i, p in enumerate(data["points"]):
        if not isinstance(p, dict) or not isinstance(p.get("id"), str) or not isinstance(p.get("metrics", {}), dict):
            raise InputError(f"{path}: points[{i}]: expected a table with id (string) and metrics (table)")
    return data


def _csv_value(text: str):
    from ..cosim.overrides import parse_value

    return None if text == "" else parse_value(text)


def read_results(path: Path) -> tuple[dict[str, Record], Path]:
    """The records of a sweep folder (summary.csv) or of a JSON file of records, by id."""
    from .file import RESERVED_COLUMNS

    path = Path(path)
    if path.is_dir():
        summary = path / "summary.csv"
        if not summary.is_file():
            raise InputError(f"{path}: no summary.csv: not a sweep folder")
        with open(summary, newline="") as f:
            rows = list(csv.DictReader(f))
        records = {}
        for r in rows:
            values = {k: _csv_value(v) for k, v in r.items() if k not in RESERVED_COLUMNS}
            records[r["id"]] = Record(r["id"], r.get("status", ""), r.get("message", ""), values)
        return records, summary
    data = _read_json(path)
    return {p["id"]: Record(p["id"], p.get("status", "ok"), p.get("message", ""),
                            {**p.get("parameters", {}), **p["metrics"]}) for p in data["points"]}, path


# -- comparing ------------------------------------------------------------------------------------------

def _tolerance(spec, default_rtol: float, default_atol: float, where: str) -> tuple[float, float, float]:
    if isinstance(spec, dict):
        if "value" not in spec:
            raise InputError(f"{where}: expected a number or {{\"value\": ..., \"rtol\": ...}}")
        value, rtol, atol = spec["value"], spec.get("rtol", default_rtol), spec.get("atol", default_atol)
    else:
        value, rtol, atol = spec, default_rtol, default_atol
    for name, v in (("value", value), ("rtol", rtol), ("atol", atol)):
        if not _is_number(v):
            raise InputError(f"{where}: {name}: expected a number, got {v!r}")
    return float(value), float(rtol), float(atol)


def compare(records: dict[str, Record], reference: dict, ref_path: Path,
            rtol: float | None = None, atol: float | None = None) -> list[Case]:
    rtol = rtol if rtol is not None else reference.get("rtol", DEFAULT_RTOL)
    atol = atol if atol is not None else reference.get("atol", 0.0)
    cases = []
    for i, ref in enumerate(reference["points"]):
        pid, rec = ref["id"], records.get(ref["id"])
        point_problem = None
        if rec is None:
            point_problem = "no such point in the results"
        elif rec.status != "ok":
            point_problem = f"the point {rec.status}: {rec.message}"
        else:
            for key, want in (ref.get("parameters") or {}).items():
                got = rec.values.get(key)
                if got != want:
                    point_problem = f"parameter {key} is {got!r}, the reference's is {want!r}"
                    break
        for name, spec in ref["metrics"].items():
            value, r, a = _tolerance(spec, rtol, atol, f"{ref_path}: points[{i}].metrics.{name}")
            if point_problem:
                cases.append(Case(pid, name, point_problem))
                continue
            got = rec.values.get(name)
            if not _is_number(got):
                cases.append(Case(pid, name, f"no value (got {got!r})"))
                continue
            if math.isnan(value) and math.isnan(got):
                cases.append(Case(pid, name, None))
                continue
            diff = abs(got - value)
            ok = diff <= a + r * abs(value)
            rel = diff / abs(value) if value else math.inf
            cases.append(Case(pid, name, None if ok else
                              f"{got!r} against the reference {value!r}: relative difference {rel:.3g}"
                              f" > rtol {r:g} (atol {a:g})"))
    return cases


# -- writing --------------------------------------------------------------------------------------------

def write_junit(path: Path, suite: str, cases: list[Case]) -> None:
    failures = sum(c.failure is not None for c in cases)
    root = ET.Element("testsuites", name="flapcosim compare", tests=str(len(cases)), failures=str(failures))
    ts = ET.SubElement(root, "testsuite", name=suite, tests=str(len(cases)), failures=str(failures),
                       errors="0", skipped="0")
    for c in cases:
        tc = ET.SubElement(ts, "testcase", classname=f"{suite}.{c.point}", name=c.metric)
        if c.failure is not None:
            ET.SubElement(tc, "failure", message=c.failure, type="out of tolerance").text = f"{c.point} {c.metric}: {c.failure}"
    ET.indent(root)
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    ET.ElementTree(root).write(path, encoding="utf-8", xml_declaration=True)


def write_reference(results: Path, ref_path: Path, rtol: float | None, atol: float | None) -> int:
    """A reference from a sweep folder (metrics: the summary columns that are not the points'
    parameters, which each point's run.json names) or from a JSON file of records."""
    records, source = read_results(results)
    points = []
    for pid, rec in records.items():
        if rec.status != "ok":
            raise InputError(f"{source}: point {pid} {rec.status}: a reference needs every point ok")
        params = {}
        if Path(results).is_dir():
            params = json.loads((Path(results) / "points" / pid / "run.json").read_text())["sweep_point"]["parameters"]
        metrics = {k: v for k, v in rec.values.items() if k not in params and _is_number(v)}
        points.append({"id": pid, **({"parameters": params} if params else {}), "metrics": metrics})
    ref = {"name": ref_path.stem, "rtol": rtol if rtol is not None else DEFAULT_RTOL,
           "atol": atol if atol is not None else 0.0, "points": points}
    ref_path.parent.mkdir(parents=True, exist_ok=True)
    ref_path.write_text(json.dumps(ref, indent=2) + "\n")
    print(f"{ref_path}: {len(points)} points, {sum(len(p['metrics']) for p in points)} metrics")
    return 0


def run(a) -> int:
    ref_path = Path(a.against)
    if a.write:
        return write_reference(Path(a.results), ref_path, a.rtol, a.atol)
    records, source = read_results(Path(a.results))
    reference = _read_json(ref_path)
    cases = compare(records, reference, ref_path, a.rtol, a.atol)
    suite = reference.get("name") or ref_path.stem
    if a.junit:
        write_junit(Path(a.junit), suite, cases)
    failed = [c for c in cases if c.failure is not None]
    for c in failed:
        print(f"FAIL {c.point} {c.metric}: {c.failure}", file=sys.stderr)
    if not a.quiet or failed:
        print(f"{source} against {ref_path}: {len(cases)} metrics compared, {len(failed)} out of tolerance")
    return 1 if failed else 0
