"""The local backend: worker processes, one episode at a time each, under a per-episode timeout.

The parent hands a job to an idle worker and waits on all workers' pipes and process sentinels
until the earliest deadline. A worker that passes its deadline is killed (SIGKILL) and replaced, its
episode recorded as a timeout; a worker that dies is replaced, its episode recorded with the exit
code. Workers fork from a fork server that imported the episode code once (fresh processes that
share no state with the runner, started in milliseconds), and ask Linux to kill them when their
parent dies; the fork server exits when the runner does, so killing the runner never leaves
workers behind.
"""
from __future__ import annotations

import ctypes
import multiprocessing
import os
import signal
import time
from collections import deque
from multiprocessing.connection import wait

from tasks.bench.jobs import Job, execute, failed_row

_PR_SET_PDEATHSIG = 1
STARTUP_GRACE = 300.0        # s a fresh worker may take to import before it starts its first episode


PRELOAD = ["tasks.bench.jobs", "tasks.episode_runner", "tasks.env", "tasks.bench.oracle_agent"]


def _die_with_parent() -> None:
    parent = os.getppid()
    try:
        ctypes.CDLL(None, use_errno=True).prctl(_PR_SET_PDEATHSIG, signal.SIGKILL)
    except (OSError, AttributeError):          # not Linux: the closed pipe still ends the worker
        pass
    if os.getppid() != parent:                 # the parent died before prctl took effect
        os._exit(1)


def _context():
    if "forkserver" not in multiprocessing.get_all_start_methods():
        return multiprocessing.get_context("spawn")
    context = multiprocessing.get_context("forkserver")
    context.set_forkserver_preload(PRELOAD)
    return context


def _worker(connection) -> None:
    _die_with_parent()
    signal.signal(signal.SIGINT, signal.SIG_IGN)          # Ctrl-C is the parent's to handle
    while True:
        try:
            job = connection.recv()
        except (EOFError, OSError):
            return
        if job is None:
            return
        connection.send(("started", None))               # the episode's clock starts now
        connection.send(("row", execute(job)))


class _Slot:
    def __init__(self, context) -> None:
        self.connection, child = context.Pipe()
        self.process = context.Process(target=_worker, args=(child,), daemon=True)
        self.process.start()
        child.close()
        self.job: Job | None = None
        self.started = self.deadline = 0.0

    def give(self, job: Job, timeout: float) -> None:
        self.connection.send(job)
        self.job, self.started, self.timeout = job, time.monotonic(), timeout
        self.deadline = self.started + timeout + STARTUP_GRACE

    def started_now(self) -> None:
        self.started = time.monotonic()
        self.deadline = self.started + self.timeout

    def kill(self) -> None:
        if self.process.is_alive():
            self.process.kill()
        self.process.join(timeout=10)
        self.connection.close()


class LocalBackend:
    """workers processes; timeout seconds per episode."""

    def __init__(self, workers: int, timeout: float) -> None:
        self.workers, self.timeout = int(workers), float(timeout)

    def run(self, jobs: list[Job], on_row) -> None:
        """Run every job; on_row(row) in the parent as each episode ends (in completion order)."""
        if not jobs:
            return
        context = _context()
        pending = deque(jobs)
        slots = [_Slot(context) for _ in range(min(self.workers, len(jobs)))]
        try:
            while pending or any(slot.job for slot in slots):
                for slot in slots:
                    if slot.job is None and pending:
                        slot.give(pending.popleft(), self.timeout)
                busy = [slot for slot in slots if slot.job is not None]
                deadline = min(slot.deadline for slot in busy)
                wait([s.connection for s in busy] + [s.process.sentinel for s in busy],
                     timeout=max(0.0, deadline - time.monotonic()))
                for k, slot in enumerate(slots):
                    if slot.job is not None:
                        slots[k] = self._collect(slot, context, on_row)
        finally:
            for slot in slots:
                try:
                    slot.connection.send(None)
                except OSError:
                    pass
            for slot in slots:
                slot.process.join(timeout=5)
                slot.kill()

    def _collect(self, slot: _Slot, context, on_row) -> _Slot:
        """The slot after looking at it: the same one, or a fresh worker in place of a dead one."""
        job = slot.job
        while slot.connection.poll():
            try:
                kind, row = slot.connection.recv()
            except (EOFError, OSError):                   # the worker is gone: let it be reaped
                slot.process.join(timeout=5)
                break
            if kind == "started":
                slot.started_now()
            else:
                slot.job = None
                on_row(row)
                return slot
        elapsed = time.monotonic() - slot.started
        if not slot.process.is_alive():
            slot.kill()
            on_row(failed_row(job, f"worker died (exit code {slot.process.exitcode})", wall_s=elapsed))
            return _Slot(context)
        if time.monotonic() >= slot.deadline:
            slot.kill()
            on_row(failed_row(job, f"timeout: the episode ran past {self.timeout:g} s (hang?)", wall_s=elapsed))
            return _Slot(context)
        return slot
