"""docs/tutorial.md, executed: its blocks in order, in an empty folder, as a user would type them.

- A block after `<!-- file: PATH -->` is written to PATH.
- A ```bash block runs (bash -eo pipefail) and must exit 0.
- A ```text block is the output of the bash block before it: each of its lines must appear, in order,
  as a whole line of that block's stdout and stderr, where `...` stands for any text.
Any other block fails the test, so nothing in the tutorial goes unrun.  The folder has `scenarios/` of
this checkout (the tutorial starts in the clone's top folder); FLAPCOSIM_CACHE is the test session's,
so the project FMUs are built once for the whole suite.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
TUTORIAL = ROOT / "docs" / "tutorial.md"
_FENCE = re.compile(r"^```(\w*)\s*$")
_FILE = re.compile(r"^<!--\s*file:\s*(\S+)\s*-->\s*$")


@dataclass
class Block:
    kind: str  # "bash", "text" or "file"
    text: str
    line: int  # of the opening fence, 1-based
    path: str | None = None


def blocks(text: str) -> list[Block]:
    out, lines, i, pending = [], text.splitlines(), 0, None
    while i < len(lines):
        m_file, m_fence = _FILE.match(lines[i]), _FENCE.match(lines[i])
        if m_file:
            pending = m_file.group(1)
        elif m_fence:
            start, lang, body = i + 1, m_fence.group(1), []
            i += 1
            while not lines[i].startswith("```"):
                body.append(lines[i])
                i += 1
            kind = "file" if pending else lang
            out.append(Block(kind, "\n".join(body) + "\n", start, pending))
            pending = None
        elif lines[i].strip():
            pending = None  # a file marker belongs to the block right after it
        i += 1
    return out


def expected_lines_appear(expected: str, *streams: str) -> str | None:
    """None when every line of `expected` matches a whole line of one of the streams (stdout, stderr), in
    that stream's order; else the first line that does not.  The streams are matched each in its own
    order, as a terminal interleaves them."""
    got = [[line.rstrip() for line in s.splitlines()] for s in streams]
    at = [0] * len(got)
    for want in (w.rstrip() for w in expected.splitlines()):
        if not want.strip():
            continue
        pattern = re.compile(".*".join(re.escape(part) for part in want.split("...")))
        for n, lines in enumerate(got):
            k = next((k for k in range(at[n], len(lines)) if pattern.fullmatch(lines[k])), None)
            if k is not None:
                at[n] = k + 1
                break
        else:
            return want
    return None


def test_the_tutorial_blocks_are_all_runnable():
    kinds = [b.kind for b in blocks(TUTORIAL.read_text())]
    assert kinds.count("bash") >= 10, kinds
    for b in blocks(TUTORIAL.read_text()):
        assert b.kind in ("bash", "text", "file"), f"docs/tutorial.md:{b.line}: a ```{b.kind} block the test does not run"
    for prev, b in zip(kinds, kinds[1:]):
        assert b != "text" or prev == "bash", "docs/tutorial.md: an output block must follow a command block"


def test_the_tutorial_runs_as_written(tmp_path, project_fmu):
    project_fmu("EMA"), project_fmu("Linkage")  # built from this checkout, in the session's cache
    (tmp_path / "scenarios").symlink_to(ROOT / "scenarios")
    env = dict(os.environ, PATH=f"{Path(sys.executable).parent}{os.pathsep}{os.environ['PATH']}",
               MPLBACKEND="Agg")
    last = None
    for b in blocks(TUTORIAL.read_text()):
        where = f"docs/tutorial.md:{b.line}"
        if b.kind == "file":
            path = tmp_path / b.path
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_text(b.text)
        elif b.kind == "bash":
            p = subprocess.run(["bash", "-eo", "pipefail", "-c", b.text], cwd=tmp_path, env=env,
                               capture_output=True, text=True)
            last = (p.stdout, p.stderr)
            assert p.returncode == 0, f"{where}: exit {p.returncode}\n{b.text}\n{p.stdout}{p.stderr}"
        else:
            missing = expected_lines_appear(b.text, *last)
            assert missing is None, (f"{where}: the output has no line {missing!r} (in order)\n"
                                     f"--- stdout:\n{last[0]}--- stderr:\n{last[1]}")
    # what the text says was written
    for name in ("table4.png", "clearance.png", "mymotor.png", "results/clearance.xml", "mywork/flap.ssp"):
        assert (tmp_path / name).stat().st_size > 0, name
    junit = (tmp_path / "results" / "softer.xml").read_text()
    assert junit.count("<testcase ") == 6 and "<failure " in junit
