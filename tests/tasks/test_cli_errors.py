"""The command line's bad inputs, as a table: each ends with exit status 2 and exactly one line on
stderr, `aif <command>: error: <what is wrong>`, never a traceback. Also: output folders are created,
task names in either spelling, `aif --version`, and a render backend that cannot work names both."""
from __future__ import annotations

import os
import subprocess
import sys
from importlib import metadata

import pytest

from robots import gl
from tasks.cli import main

BENCH = ["bench", "--agent", "oracle", "--out"]
AGENTS = "aif, aif-noretry, aif-noreplan, baseline, oracle, oracle-physical"

CASES = [
    (["scene", "--task", "Cook", "--out", "x.png"],
     "aif scene: error: argument --task: unknown task 'Cook' (choose from TidyHouse, PrepareGroceries, SetTable)"),
    (["scene", "--task", "SetTable", "--split", "dev", "--out", "x.png"],
     "aif scene: error: argument --split: unknown split 'dev' (choose from train, val, test)"),
    (["scene", "--task", "SetTable", "--index", "-1", "--out", "x.png"],
     "aif scene: error: argument --index: must be >= 0, got -1"),
    (["scene", "--task", "SetTable", "--index", "1.5", "--out", "x.png"],
     "aif scene: error: argument --index: '1.5' is not an integer"),
    (["scene", "--task", "SetTable", "--seed", "-3", "--out", "x.png"],
     "aif scene: error: argument --seed: must be >= 0, got -3"),
    (["scene", "--task", "SetTable", "--out", "map.gif"],
     "aif scene: error: argument --out: unsupported suffix '.gif' in 'map.gif' (use .png, .pdf, .svg)"),
    (["scene", "--task", "SetTable", "--out", "map"],
     "aif scene: error: argument --out: unsupported suffix '(none)' in 'map' (use .png, .pdf, .svg)"),
    (["scene", "--task", "SetTable"], "aif scene: error: the following arguments are required: --out"),
    (["robot", "fetch", "--out", "fetch.txt"],
     "aif robot: error: argument --out: unsupported suffix '.txt' in 'fetch.txt' (use .xml, .mjcf)"),
    (["robot", "kuka", "--out", "kuka.xml"], "aif robot: error: argument robot: invalid choice: 'kuka' (choose from 'fetch')"),
    (["graph", "--model", "nope", "--out", "g.dot"],
     "aif graph: error: argument --model: invalid choice: 'nope' (choose from 'agent', 'pymdp_random', 'two_level')"),
    (["cook"], "aif: error: argument COMMAND: invalid choice: 'cook' (choose from 'bench', 'episode', 'graph', 'map', 'robot', 'scene')"),
    (["bench", "--task", "Cook", "--out", "b"],
     "aif bench: error: argument --task: unknown task 'Cook' (choose from TidyHouse, PrepareGroceries, SetTable or all)"),
    (["bench", "--split", "dev", "--out", "b"],
     "aif bench: error: argument --split: unknown split 'dev' (choose from train, val, test)"),
    (["bench", "--agent", "nope", "--out", "b"], f"aif bench: error: unknown agent 'nope' (one of {AGENTS}, or module:factory)"),
    (["bench", "--agent", "no_such_module:make", "--out", "b"],
     "aif bench: error: agent 'no_such_module:make' needs no_such_module.make, but module 'no_such_module' cannot be "
     "imported (not built yet?)"),
    (["bench", "--agent", "oracle,oracle", "--out", "b"], "aif bench: error: an agent is named twice in 'oracle,oracle'"),
    (["bench", "--episodes", "0", "--out", "b"], "aif bench: error: argument --episodes: must be >= 1, got 0"),
    (["bench", "--seeds", "two", "--out", "b"], "aif bench: error: argument --seeds: 'two' is not an integer"),
    (["bench", "--workers", "-2", "--out", "b"], "aif bench: error: argument --workers: must be >= 1, got -2"),
    (["bench", "--max-steps", "0", "--out", "b"], "aif bench: error: argument --max-steps: must be >= 1, got 0"),
    (["bench", "--episode-timeout", "0", "--out", "b"], "aif bench: error: argument --episode-timeout: must be > 0 seconds, got 0"),
    (["bench", "--grasp-failure", "1.5", "--out", "b"],
     "aif bench: error: argument --grasp-failure: a probability is in [0, 1], got 1.5"),
    (["bench", "--base-noise", "-0.1", "--out", "b"],
     "aif bench: error: argument --base-noise: a standard deviation is >= 0, got -0.1"),
    (["bench", "--sensor-noise", "nan", "--out", "b"], "aif bench: error: argument --sensor-noise: 'nan' is not a finite number"),
    (["bench", "--backend", "dask", "--out", "b"],
     "aif bench: error: argument --backend: invalid choice: 'dask' (choose from 'local', 'ray')"),
    ([*BENCH, "b", "--address", "10.0.0.1:6379"], "aif bench: error: --address needs --backend ray"),
    (["bench"], "aif bench: error: the following arguments are required: --out"),
]


@pytest.mark.parametrize("argv, message", CASES, ids=[" ".join(argv) for argv, _ in CASES])
def test_a_user_mistake_is_one_line_and_exit_2(argv, message, run_cli, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)                    # nothing is written, and nothing would land in the repo
    assert run_cli(argv) == (2, [message])
    assert list(tmp_path.iterdir()) == []           # a refused command creates no folder


def test_an_output_that_is_a_file_or_under_a_file(tmp_path, run_cli):
    (tmp_path / "taken").write_text("x")
    assert run_cli([*BENCH, str(tmp_path / "taken")]) == (
        2, [f"aif bench: error: --out {tmp_path / 'taken'} is a file, not a folder"])
    assert run_cli(["robot", "fetch", "--out", str(tmp_path / "taken" / "fetch.xml")]) == (
        2, [f"aif robot: error: cannot create the folder '{tmp_path / 'taken'}' (File exists)"])


def test_the_console_script_prints_no_traceback(tmp_path):
    done = subprocess.run(["aif", "scene", "--task", "SetTable", "--index", "-4", "--out", "m.png"],
                          capture_output=True, text=True, cwd=tmp_path)
    assert (done.returncode, done.stderr) == (2, "aif scene: error: argument --index: must be >= 0, got -4\n")


def test_output_folders_are_created_and_task_names_in_either_spelling(tmp_path, capsys):
    out = tmp_path / "a" / "b" / "fetch.xml"
    assert main(["robot", "fetch", "--out", str(out)]) == 0 and out.stat().st_size > 1000
    out = tmp_path / "maps" / "val" / "set_table.png"
    assert main(["scene", "--task", "set_table", "--split", "val", "--index", "2", "--out", str(out)]) == 0
    assert out.exists() and "SetTable val #2" in capsys.readouterr().out


def test_version():
    done = subprocess.run(["aif", "--version"], capture_output=True, text=True)
    assert (done.returncode, done.stdout) == (0, f"aif {metadata.version('aif')}\n")


def test_a_chosen_backend_that_cannot_render_names_egl_and_osmesa(monkeypatch):
    monkeypatch.setattr(gl, "BACKEND", "osmesa")
    monkeypatch.setattr(gl, "PROBE_ERRORS", {})
    monkeypatch.setattr(gl, "_WORKING", set())
    monkeypatch.setitem(gl._PROBES, "osmesa", lambda: "libOSMesa.so.8 not loadable")
    monkeypatch.setitem(gl._PROBES, "egl", lambda: "no EGL display could be initialised")
    with pytest.raises(gl.RenderBackendError) as error:
        gl.gl_context(64, 64)
    assert str(error.value) == ("offscreen rendering with MUJOCO_GL=osmesa failed (osmesa: libOSMesa.so.8 not loadable; "
                                "egl: no EGL display could be initialised); install libegl1 (EGL) or libosmesa6 "
                                "(OSMesa), or set MUJOCO_GL")


@pytest.mark.skipif(gl._osmesa_works() is None, reason="OSMesa is installed here")
def test_missing_osmesa_is_a_render_error_not_null_function_error():
    code = "from robots.gl import gl_context\ngl_context(64, 64)\n"
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          env={**os.environ, "MUJOCO_GL": "osmesa"})
    last = done.stderr.strip().splitlines()[-1]
    assert done.returncode == 1 and "NullFunctionError" not in done.stderr
    assert last.startswith("robots.gl.RenderBackendError: offscreen rendering with MUJOCO_GL=osmesa failed (osmesa: ")
    assert "egl: " in last


@pytest.mark.parametrize("argv, message", [
    (["episode", "--task", "Cooking"], "aif episode: error: argument --task: unknown task 'Cooking'"),
    (["episode", "--task", "SetTable", "--index", "-1"], "aif episode: error: argument --index: "),
    (["episode", "--task", "SetTable", "--record", "out.mp4"], "aif episode: error: argument --record: unsupported suffix"),
    (["episode", "--task", "SetTable", "--agent", "nobody"], "aif episode: error: unknown agent 'nobody'"),
])
def test_episode_mistakes_are_one_line_and_exit_2(argv, message, run_cli):
    status, lines = run_cli(argv)
    assert status == 2 and len(lines) == 1 and lines[0].startswith(message)
