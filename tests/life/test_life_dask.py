"""`flapcosim life --scheduler`: the runs of each update on a real Dask cluster (conftest.dask_cluster),
whose workers see none of the study's files: the worn profiles travel with the runs and come back
with their results.  The study gives the local pool's numbers, bit for bit, stops on SIGINT and
resumes to the updates of an uninterrupted one."""

import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


def _life_file(folder: Path) -> Path:
    scen = ROOT / "scenarios" / "linkage" / "no_ema_j1.toml"
    f = folder / "j1_life.toml"
    f.write_text(f'''name = "j1_life"
[mission]
cycles = 1e6
max_increment = 0.1
[[mission.phases]]
scenario = "{scen}"
[wear]
"linkage.joint1.wear.enabled" = true
"linkage.joint1.wear.coefficient" = 0.05
[limits]
"joint1.clearance" = 1.4e-4
''')
    return f


def _cli(cwd: Path, *args) -> subprocess.Popen:
    """The study in `cwd`, its results folder given relative to it (runs of 1 s: 2 cycles)."""
    return subprocess.Popen([sys.executable, "-m", "flapcosim", "life", *map(str, args), "--set", "experiment.stop=1.0"],
                            cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)


def _numbers(out: Path) -> dict:
    d = json.loads((out / "life.json").read_text())
    assert d.pop("wall_time_s") > 0.0
    return d


def _profiles(out: Path) -> dict:
    return {str(p.relative_to(out)): p.read_bytes() for p in sorted(out.glob("**/joint1.csv"))}


@pytest.fixture(scope="module")
def local_study(tmp_path_factory, project_fmu):
    """The study on the local pool, the reference."""
    project_fmu("Linkage")
    tmp = tmp_path_factory.mktemp("local")
    f = _life_file(tmp)
    p = _cli(tmp, f, "--out", "out", "--workers", "2", "--quiet")
    text, _ = p.communicate()
    assert p.returncode == 0, text
    d = _numbers(tmp / "out")
    assert d["status"] == "limits" and len(d["updates"]) >= 3
    return f, tmp / "out", d


def test_a_life_study_on_dask_gives_the_numbers_of_the_local_pool(tmp_path, dask_cluster, local_study):
    f, local_out, local = local_study
    p = _cli(tmp_path, f, "--out", "out", "--scheduler", dask_cluster["address"])
    text, _ = p.communicate()
    assert p.returncode == 0, text
    out = tmp_path / "out"
    assert _numbers(out) == local  # every update's clearances, volumes, indices, and the life, bit for bit
    assert _profiles(out) == _profiles(local_out)  # the profiles each update ran on and each run ended with
    run = json.loads((out / "runs" / "u0001" / "no_ema_j1" / "run.json").read_text())
    assert run["status"] == "ok"
    assert run["input_files"] == {"linkage.joint1.wear.profile_file": "out/profiles/u0001/joint1.csv"}  # as given
    assert list(dask_cluster["worker_cwd"].iterdir()) == []  # nothing written where the workers run
    # the workers ran the FMU the study sent (their own cache holds it), not a build of their own
    assert [p.name for p in (dask_cluster["worker_cache"] / "received").glob("*/*.fmu")] == ["Linkage.fmu"]
    assert not (dask_cluster["worker_cache"] / "fmus").exists()


def test_an_interrupted_dask_life_resumes_to_the_same_updates(tmp_path, dask_cluster, local_study):
    f, _, local = local_study
    out = tmp_path / "out"
    p = _cli(tmp_path, f, "--out", "out", "--scheduler", dask_cluster["address"])
    while not (out / "profiles" / "u0002").is_dir():  # the study has made two updates
        assert p.poll() is None, p.stdout.read()
        time.sleep(0.05)
    p.send_signal(signal.SIGINT)
    text, _ = p.communicate()
    assert p.returncode == 130, text
    stopped = json.loads((out / "life.json").read_text())
    assert stopped["status"] == "interrupted" and 2 <= len(stopped["updates"]) < len(local["updates"])
    p = _cli(tmp_path, f, "--out", "out", "--scheduler", dask_cluster["address"], "--resume")
    text, _ = p.communicate()
    assert p.returncode == 0, text
    again = _numbers(out)
    assert again["updates"] == local["updates"] and again["life"] == local["life"] and again["status"] == "limits"


def test_bad_scheduler_options_are_one_line_and_exit_2(tmp_path):
    f = _life_file(tmp_path)
    for args, message in ((["--scheduler", "tcp://127.0.0.1:9"], "--scheduler tcp://127.0.0.1:9: cannot connect"),
                          (["--scheduler", "tcp://127.0.0.1:9", "--workers", "2"], "--workers applies to local runs")):
        p = _cli(tmp_path, f, "--out", "out", *args)
        text, _ = p.communicate()
        assert p.returncode == 2 and message in text and len(text.strip().splitlines()) == 1, text
    assert not (tmp_path / "out").exists()
