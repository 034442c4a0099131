"""The Ray backend: the same episodes as Ray tasks (at most `workers` in flight), same results.

address=None starts a local Ray (ray.init with `workers` CPUs) and shuts it down after; an address
joins that cluster. An episode past the timeout is cancelled (force) and recorded as a timeout; a
task lost with its worker is recorded with Ray's error.
"""
from __future__ import annotations

import time

from tasks.bench.jobs import Job, execute, failed_row


class RayBackend:
    def __init__(self, workers: int, timeout: float, address: str | None = None) -> None:
        self.workers, self.timeout, self.address = int(workers), float(timeout), address

    def run(self, jobs: list[Job], on_row) -> None:
        if not jobs:
            return
        import ray

        started_here = not ray.is_initialized()
        if started_here:
            if self.address:
                ray.init(address=self.address, log_to_driver=False)
            else:
                ray.init(num_cpus=self.workers, include_dashboard=False, log_to_driver=False)
        remote = ray.remote(num_cpus=1, max_retries=0)(execute)
        pending, in_flight = list(reversed(jobs)), {}
        try:
            while pending or in_flight:
                while pending and len(in_flight) < self.workers:
                    job = pending.pop()
                    in_flight[remote.remote(job)] = (job, time.monotonic())
                earliest = min(started for _, started in in_flight.values()) + self.timeout
                ready, _ = ray.wait(list(in_flight), num_returns=1, timeout=max(0.01, earliest - time.monotonic()))
                for ref in ready:
                    job, started = in_flight.pop(ref)
                    try:
                        row = ray.get(ref)
                    except Exception as error:          # the worker died or the task was lost
                        row = failed_row(job, f"ray: {type(error).__name__}: {error}".splitlines()[0],
                                         wall_s=time.monotonic() - started)
                    on_row(row)
                now = time.monotonic()
                for ref, (job, started) in list(in_flight.items()):
                    if now - started >= self.timeout:
                        ray.cancel(ref, force=True)
                        del in_flight[ref]
                        on_row(failed_row(job, f"timeout: the episode ran past {self.timeout:g} s (hang?)",
                                          wall_s=now - started))
        finally:
            for ref in in_flight:
                ray.cancel(ref, force=True)
            if started_here:
                ray.shutdown()
