"""fg_engine.precompile: prototyped kernels compiled side by side, worker processes writing numba's
cache that this process loads; and the discrete plans calling their kernels with their prototypes.

The compiling runs happen in fresh processes on an emptied cache folder (NUMBA_CACHE_DIR), so
what each process compiled or loaded is read from the dispatchers' own cache statistics.
"""
from __future__ import annotations

import json
import os
import subprocess
import sys

import numba
import pytest

from fg_engine.compiled import parse_prototype

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

# Two discrete kernels (about a second each on an emptied cache); prints, per kernel, whether this
# process loaded it from the cache (a worker compiled it) and how many it compiled itself.
TWO_KERNELS = """
import json, sys
import fg_engine.precompile as precompile
from fg_engine.discrete import fused_kernels as k
{patch}
pending = precompile.precompile([k.add_messages, k.reduce_free, k.add_messages])
kernels = (k.add_messages, k.reduce_free)
print(json.dumps(dict(
    pending=[d.py_func.__name__ for d, _ in pending],
    loaded=[sum(d.stats.cache_hits.values()) for d in kernels],
    compiled=[sum(d.stats.cache_misses.values()) for d in kernels],
    ready=[d.prototype in d.overloads for d in kernels])))
"""


def _run(code: str, cache: str, workers: str = "1") -> dict:
    env = dict(os.environ, NUMBA_CACHE_DIR=cache, FG_ENGINE_COMPILE_WORKERS=workers)
    done = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, cwd=ROOT, check=True)
    return json.loads(done.stdout.strip().splitlines()[-1])


def test_a_prototype_spells_the_argument_types() -> None:
    assert parse_prototype("F2 I1r f i b B3") == (
        numba.types.Array(numba.float64, 2, "C"), numba.types.Array(numba.int64, 1, "C", readonly=True),
        numba.float64, numba.int64, numba.boolean, numba.types.Array(numba.boolean, 3, "C"))
    for wrong in ("F", "F0", "X1", "f2", "I1x"):
        with pytest.raises(ValueError, match=repr(wrong)):
            parse_prototype(wrong)


SPAWN = "precompile._forkable = lambda: False"          # a new interpreter instead of a fork


@pytest.mark.skipif(len(os.sched_getaffinity(0)) < 2, reason="a worker needs a second CPU")
@pytest.mark.parametrize("patch", ["", SPAWN], ids=["forked", "spawned"])
def test_a_worker_compiles_its_share_into_the_cache_this_process_loads(tmp_path, patch) -> None:
    first = _run(TWO_KERNELS.format(patch=patch), str(tmp_path))
    assert sorted(first["pending"]) == ["add_messages", "reduce_free"]     # each once
    assert first["ready"] == [True, True]
    # one kernel compiled here, the other by the worker and loaded from the cache it wrote
    assert sorted(first["loaded"]) == [0, 1] and sorted(first["compiled"]) == [0, 1]
    again = _run(TWO_KERNELS.format(patch=patch), str(tmp_path))
    assert again == dict(pending=[], loaded=[1, 1], compiled=[0, 0], ready=[True, True])


# The same inside a daemonic multiprocessing worker (the benchmark runner's episode workers are),
# which multiprocessing does not let start processes of its own.
IN_A_DAEMON = """
import json, multiprocessing
import fg_engine.precompile as precompile
from fg_engine.discrete import fused_kernels as k


def run(answers):
    precompile.precompile([k.add_messages, k.reduce_free])
    kernels = (k.add_messages, k.reduce_free)
    answers.put(dict(loaded=[sum(d.stats.cache_hits.values()) for d in kernels],
                     compiled=[sum(d.stats.cache_misses.values()) for d in kernels]))


context = multiprocessing.get_context("fork")
answers = context.SimpleQueue()
daemon = context.Process(target=run, args=(answers,), daemon=True)
daemon.start()
daemon.join()
print(json.dumps(answers.get() if daemon.exitcode == 0 else dict(exitcode=daemon.exitcode)))
"""


@pytest.mark.skipif(len(os.sched_getaffinity(0)) < 2, reason="a worker needs a second CPU")
def test_a_daemonic_process_starts_its_worker_too(tmp_path) -> None:
    inside = _run(IN_A_DAEMON, str(tmp_path))
    assert sorted(inside["loaded"]) == [0, 1] and sorted(inside["compiled"]) == [0, 1]


def test_without_workers_everything_compiles_here(tmp_path) -> None:
    alone = _run(TWO_KERNELS.format(patch=""), str(tmp_path), workers="0")
    assert alone["loaded"] == [0, 0] and alone["compiled"] == [1, 1] and alone["ready"] == [True, True]


def test_a_worker_cap_that_is_not_a_number_is_refused_by_name(monkeypatch) -> None:
    from fg_engine.precompile import _workers
    monkeypatch.setenv("FG_ENGINE_COMPILE_WORKERS", "two")
    with pytest.raises(ValueError, match="FG_ENGINE_COMPILE_WORKERS .* got 'two'"):
        _workers(3)
    monkeypatch.setenv("FG_ENGINE_COMPILE_WORKERS", "")
    assert _workers(3) == min(len(os.sched_getaffinity(0)) - 1, 2)
    monkeypatch.setenv("FG_ENGINE_COMPILE_WORKERS", "0")
    assert _workers(3) == 0


@pytest.mark.skipif(len(os.sched_getaffinity(0)) < 2, reason="a worker needs a second CPU")
@pytest.mark.parametrize("patch", [
    "import os; precompile._compile_quietly = lambda share: os._exit(1)",
    SPAWN + "; precompile._address = lambda d: ('no_such_module', d.py_func.__name__)"],
    ids=["forked", "spawned"])
def test_a_failed_worker_leaves_its_share_to_this_process(tmp_path, patch) -> None:
    broken = _run(TWO_KERNELS.format(patch=patch), str(tmp_path))
    assert broken["ready"] == [True, True] and broken["compiled"] == [1, 1] and broken["loaded"] == [0, 0]


FORKABLE = """
import json, sys, threading, types
from fg_engine.precompile import _forkable
alone = _forkable()
release = threading.Event()
waiting = threading.Thread(target=release.wait)
waiting.start()
threaded = _forkable()
release.set()
waiting.join()
sys.modules["jax"] = types.ModuleType("jax")
print(json.dumps([alone, threaded, _forkable()]))
"""


def test_a_process_with_another_python_thread_or_jax_is_not_forked() -> None:
    done = subprocess.run([sys.executable, "-c", FORKABLE], capture_output=True, text=True, cwd=ROOT, check=True)
    assert json.loads(done.stdout.strip().splitlines()[-1]) == [True, False, False]


DISCRETE_PLANS = """
import json, sys
import numpy as np
sys.path.insert(0, "examples/benchmarks")
from discrete_vs_pymdp import SIZES, model_for
from fg_engine.interop.pymdp import from_arrays
rows = []
for size in SIZES[:3]:
    model = model_for(size)
    agent = from_arrays(**model.arrays())
    for _ in range(2):
        agent.infer_states(model.observations[0]); agent.infer_policies(); agent.sample_action(np.random.default_rng(0))
    for rule in agent.scheduler.running_rules("agent").values():
        for kernel in rule.compiled_kernels():
            rows.append([kernel.py_func.__name__, kernel.prototype in kernel.overloads, len(kernel.overloads)])
print(json.dumps(rows))
"""


def test_the_discrete_plans_call_their_kernels_with_their_prototypes() -> None:
    """Three sizes, two cycles each: every kernel a plan declares has its prototype's overload and
    no other (a call with other argument types would have compiled a second one)."""
    done = subprocess.run([sys.executable, "-c", DISCRETE_PLANS], capture_output=True, text=True, cwd=ROOT, check=True)
    rows = json.loads(done.stdout.strip().splitlines()[-1])
    assert {name for name, _, _ in rows} == {"parallel_fixed_point", "neg_efe", "reduce_free", "policy_posterior",
                                             "draw_policy"}
    assert all(has and count == 1 for _, has, count in rows), rows
