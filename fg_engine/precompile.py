"""Compiling a plan's kernels side by side on a fresh machine, before its first tick.

numba compiles one function at a time, under a process-wide lock, and a fused plan's kernels are
seconds each on an emptied cache (the arm level: about 8 s in all). `precompile(kernels)` takes
the kernels declared with a prototype (`fg_engine.compiled.kernel(prototype=...)`), keeps those
neither in memory nor in numba's on-disk cache, and compiles them in parallel: up to one worker
process per spare CPU writes its share into the cache while this process compiles the rest; this
process then loads the workers' results from the cache. The compiled code is the same whichever
process compiled it, so what the kernels compute does not change. Shares are balanced by the
bytecode size of each kernel and the helpers it calls.

A worker is a fork of this process on Linux (it starts at once, with the kernels' modules imported
and numba set up, which is done here first so that no worker pays it again) unless another Python
thread runs (it may hold a lock the child needs) or jax is loaded (XLA's thread pools, and jax
warns against forking); then a new interpreter (`fg_engine.compile_worker`). The child only
compiles: native thread pools such as OpenBLAS's hold no lock it takes. A worker that fails,
hangs (stopped after _WORKER_TIMEOUT) or cannot write the cache costs nothing but time: whatever
the cache lacks afterwards is compiled here. The main process's CPU time does not include its
workers'. `FG_ENGINE_COMPILE_WORKERS` caps the workers (0: compile everything in this process).
"""
from __future__ import annotations

import os
import pickle
import select
import signal
import subprocess
import sys
import threading
import warnings
from typing import Iterable

from numba.core.registry import cpu_target

# What starting a new interpreter as a worker costs (importing numba and the kernels' modules), in
# bytecode bytes of compile work: about 0.5 s, at about 1 s per 1,400 bytes (the arm's kernels).
# numba's own set-up at the first compile (about 0.4 s) is then paid by every process alike. A
# fork starts at once, its set-up done.
_SPAWN_START = 800
# Seconds a worker may take (a share is seconds of work); past it, it is stopped.
_WORKER_TIMEOUT = 600.0


def precompile(kernels: Iterable) -> list:
    """Compile (or load) every prototyped kernel in `kernels` now; returns the (kernel, argument
    types) pairs that were missing from memory and cache (compiled here or by a worker)."""
    pending = _missing(kernels)
    if not pending:
        return []
    count = _workers(len(pending))
    forking = count > 0 and _forkable()
    if forking:                                 # numba's set-up (its first compile does it), inherited
        cpu_target.typing_context.refresh()
        cpu_target.target_context.refresh()
    shares = _shares(pending, count, 0 if forking else _SPAWN_START)
    workers = [(_fork if forking else _start)(share) for share in shares[1:]]
    for dispatcher, signature in shares[0]:
        dispatcher.compile(signature)
    for worker in workers:
        _wait(worker)
    for dispatcher, signature in pending:       # from the cache the workers wrote (or compiled here)
        dispatcher.compile(signature)
    return pending


def _missing(kernels: Iterable) -> list:
    pending, seen = [], set()
    for dispatcher in kernels:
        signature = getattr(dispatcher, "prototype", None)
        if signature is None or id(dispatcher) in seen:
            continue
        seen.add(id(dispatcher))
        if signature in dispatcher.overloads or _cached(dispatcher, signature):
            if signature not in dispatcher.overloads:
                dispatcher.compile(signature)   # a cache hit: load it now, as a first call would
            continue
        pending.append((dispatcher, signature))
    return pending


def _cached(dispatcher, signature) -> bool:
    """Whether numba's on-disk cache holds this overload (its index for the function's current source)."""
    cache = getattr(dispatcher, "_cache", None)
    try:
        key = cache._index_key(signature, dispatcher.targetctx.codegen())
        return key in cache._cache_file._load_index()
    except AttributeError:                      # no disk cache (numba's NullCache): compile here
        return False


def _workers(count: int) -> int:
    cpus = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)
    limit = os.environ.get("FG_ENGINE_COMPILE_WORKERS", "").strip()     # unset or empty: no cap
    if limit and not limit.isdigit():
        raise ValueError(f"FG_ENGINE_COMPILE_WORKERS must be a whole number of workers (0: none), got {limit!r}")
    spare = cpus - 1 if not limit else min(cpus - 1, int(limit))
    return max(0, min(spare, count - 1))


def _cost(dispatcher, seen: set | None = None) -> int:
    """Bytecode bytes of the kernel and of every compiled function it calls (each counted once)."""
    seen = set() if seen is None else seen
    function = dispatcher.py_func
    if id(function) in seen:
        return 0
    seen.add(id(function))
    total = len(function.__code__.co_code)
    for name in function.__code__.co_names:
        callee = function.__globals__.get(name)
        if hasattr(callee, "py_func") and hasattr(callee, "overloads"):
            total += _cost(callee, seen)
    return total


def _shares(pending: list, workers: int, start: int) -> list[list]:
    """pending split into 1 + workers shares (this process first), largest kernels first, each to
    the share that would finish first (a worker's share starts with its start-up cost `start`)."""
    loads = [0] + [start] * workers
    shares: list[list] = [[] for _ in loads]
    for cost, item in sorted(((_cost(item[0]), item) for item in pending), key=lambda entry: -entry[0]):
        k = loads.index(min(loads))
        shares[k].append(item)
        loads[k] += cost
    return [shares[0]] + [share for share in shares[1:] if share]


def _address(dispatcher) -> tuple[str, str]:
    """(module, attribute) under which a worker finds the same dispatcher."""
    module = sys.modules[dispatcher.py_func.__module__]
    for name, value in vars(module).items():
        if value is dispatcher:
            return module.__name__, name
    raise LookupError(f"{dispatcher.py_func.__qualname__} is not a module attribute of {module.__name__}")


def _start(share: list):
    try:
        job = dict(path=sys.path, items=[(*_address(d), signature) for d, signature in share])
    except LookupError:
        return None                             # compiled here afterwards
    try:
        worker = subprocess.Popen([sys.executable, "-m", "fg_engine.compile_worker"], stdin=subprocess.PIPE,
                                  stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        worker.stdin.write(pickle.dumps(job))
        worker.stdin.close()
    except OSError:                             # no interpreter to start (an embedded Python): compiled here
        return None
    return worker


def _forkable() -> bool:
    # Linux only: on macOS a fork without exec is unsafe once system frameworks are loaded
    return sys.platform.startswith("linux") and threading.active_count() == 1 and "jax" not in sys.modules


class _Forked:
    """A forked worker: its pid, and the read end of a pipe whose write end only it holds (the
    pipe reads end-of-file when it exits)."""

    def __init__(self, pid: int, done: int) -> None:
        self.pid, self.done = pid, done


def _fork(share: list) -> _Forked | None:
    """A fork of this process compiling `share` into the cache (its output discarded). os.fork,
    not multiprocessing: a daemonic multiprocessing worker (the benchmark's) may not start one."""
    for stream in (sys.stdout, sys.stderr):     # nothing buffered here is written twice
        if stream is not None:
            stream.flush()
    done, held = os.pipe()
    try:
        with warnings.catch_warnings():         # Python 3.12+ warns of any native thread (see above)
            warnings.filterwarnings("ignore", "This process .* is multi-threaded", DeprecationWarning)
            pid = os.fork()
    except OSError:                             # no process to spare: compiled here
        os.close(done)
        os.close(held)
        return None
    if pid == 0:                                # the worker: compile, then leave without any clean-up of the parent's
        code = 1
        try:
            os.close(done)
            _compile_quietly(share)
            code = 0
        finally:
            os._exit(code)
    os.close(held)
    return _Forked(pid, done)


def _compile_quietly(share: list) -> None:
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, 1)
    os.dup2(devnull, 2)
    for dispatcher, signature in share:
        try:
            dispatcher.compile(signature)
        except Exception:                       # noqa: BLE001 (the parent compiles it instead)
            pass


def _wait(worker) -> None:
    if worker is None:
        return
    if isinstance(worker, _Forked):
        finished, _, _ = select.select([worker.done], [], [], _WORKER_TIMEOUT)
        if not finished:                        # a stuck worker: its share is compiled here
            os.kill(worker.pid, signal.SIGKILL)
        os.waitpid(worker.pid, 0)
        os.close(worker.done)
        return
    try:
        worker.wait(timeout=_WORKER_TIMEOUT)
    except subprocess.TimeoutExpired:
        worker.kill()
        worker.wait()
