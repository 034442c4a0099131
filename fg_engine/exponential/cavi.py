"""The map's update rule: streaming coordinate-ascent variational inference, one pass per frame.

Per frame of points (n, 6):
1. release components in use with fewer than `min_count` absorbed points (unused);
2. E-step: r_nk = softmax_k(E[ln pi_k] + E[ln N(x_n | mu_k, Lambda_k)] + E[ln N(c_n | a_k, tau^-1)])
   over each point's candidate components (fused kernel; statistics summed on the fly);
3. re-seed: points farther than `reseed_distance` standard deviations (Mahalanobis, expected
   precision) from every component are poorly explained; walking them in random order, each one
   still unexplained gets a free component (prior located at the point), and the E-step is redone
   for the points near the new components (all points with AllComponents);
4. (iterations > 1: E-steps again against prior + past + this frame's statistics;)
5. M-step: the frame's statistics are added to the map's for good; the posterior is prior + sum.
No point is kept after its frame.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from fg_engine.errors import ModelError
from fg_engine.exponential.candidates import CandidateSearch, NearestComponents
from fg_engine.exponential.evidence import PointCloudObservation, as_points
from fg_engine.exponential.kernels import assign_and_accumulate, choose_seeds
from fg_engine.exponential.mixture import GaussianMixtureMap
from fg_engine.exponential.posterior import MixturePosterior
from fg_engine.exponential.statistics import SufficientStatistics
from fg_engine.graph import Graph
from fg_engine.level import Level, UpdateRule
from fg_engine.variables import Variable


@dataclass
class FrameReport:
    """What one frame did: points seen, components seeded and released, and (with record_elbo)
    the ELBO after every half-step (E then M, alternately; E-step values use the previous globals)."""

    points: int
    seeded: int
    released: int
    elbo_trace: list[float] = field(default_factory=list)


class StreamingCAVI(UpdateRule):
    """candidates: which components each point is compared with (default the 16 nearest means);
    iterations: CAVI passes per frame (1 = one pass, as streaming VB); reseed_distance: standard
    deviations beyond which a point is poorly explained; min_count: absorbed points below which a
    component counts as unused; seed_reach: prior standard deviations around a new component within
    which points are reassigned (NearestComponents; AllComponents redoes every point); record_elbo:
    fill FrameReport.elbo_trace (costs an ELBO per half-step)."""

    def __init__(self, candidates: CandidateSearch | None = None, *, iterations: int = 1,
                 reseed_distance: float = 4.0, min_count: float = 1.0, seed_reach: float = 6.0,
                 record_elbo: bool = False) -> None:
        if int(iterations) != iterations or iterations < 1:
            raise ModelError(f"StreamingCAVI needs iterations >= 1, got {iterations!r}")
        if not reseed_distance > 0 or not min_count >= 0:
            raise ModelError(f"StreamingCAVI needs reseed_distance > 0 and min_count >= 0, got "
                             f"{reseed_distance!r}, {min_count!r}")
        self.candidates = candidates or NearestComponents()
        self.iterations, self.reseed_distance, self.min_count = int(iterations), float(reseed_distance), float(min_count)
        self.seed_reach = float(seed_reach)
        self.record_elbo = record_elbo
        self.last_report: FrameReport | None = None

    def sweep(self, graph: Graph, level: Level, variables: list[Variable]) -> None:
        for mixture in variables:
            for factor in graph.neighbours(mixture):
                if isinstance(factor, PointCloudObservation):
                    frame = factor.take()
                    if frame is not None and len(frame):
                        self.update(mixture, frame)

    def update(self, mixture: GaussianMixtureMap, points: np.ndarray) -> FrameReport:
        """Absorb one frame of points (n, 6) into `mixture`."""
        points = as_points(points, mixture.name)
        unused = np.flatnonzero(mixture.in_use & (mixture.stats.counts < self.min_count))
        mixture.release(unused)
        report = FrameReport(len(points), 0, len(unused))
        frame = SufficientStatistics.zeros(mixture.components)
        best = np.empty(len(points))
        q = mixture.posterior()
        candidates = self._candidates(q, np.flatnonzero(mixture.in_use), points)
        self._e_step(mixture, q, points, candidates, frame, best)
        seeded = self._seed(mixture, points, best)
        report.seeded = len(seeded)
        if len(seeded):
            q = mixture.posterior()          # unchanged for the old components (seeds were free)
            self._redo_near_seeds(mixture, q, points, candidates, seeded, frame, best)
        self._record(report, mixture, q, frame)
        for _ in range(1, self.iterations):
            q = mixture.posterior(mixture.stats.plus(frame))
            self._record(report, mixture, q, frame)
            frame.clear()
            candidates = self._candidates(q, np.flatnonzero(mixture.in_use), points)
            self._e_step(mixture, q, points, candidates, frame, best)
            self._record(report, mixture, q, frame)
        mixture.absorb(frame)
        if self.record_elbo:
            report.elbo_trace.append(mixture.elbo())
        self.last_report = report
        return report

    def _redo_near_seeds(self, mixture: GaussianMixtureMap, q: MixturePosterior, points: np.ndarray,
                         candidates: np.ndarray | None, seeded: np.ndarray, frame: SufficientStatistics,
                         best: np.ndarray) -> None:
        """Redo the E-step of the points near the new components, with those added to their candidates:
        their first-pass share is taken back (weight -1), then added again over the joined candidates."""
        reach = self.seed_reach * np.sqrt(np.linalg.eigvalsh(mixture.prior.covariance).max())
        if candidates is None:                   # no component before this frame: every point is new
            rows = np.arange(len(points))
        else:
            rows = np.flatnonzero(self.candidates.affected(q.means[seeded], points[:, :3], reach))
        if len(rows) == 0:
            return
        near = np.ascontiguousarray(points[rows])
        old = None if candidates is None else (candidates if len(candidates) == 1 else candidates[rows])
        near_best = np.empty(len(rows))
        if old is not None:
            self._e_step(mixture, q, near, old, frame, near_best, weight=-1.0)
        joined = _join(old, self.candidates.added(q.means[seeded], seeded, near[:, :3]))
        self._e_step(mixture, q, near, joined, frame, near_best)
        best[rows] = near_best

    def _candidates(self, q: MixturePosterior, ids: np.ndarray, points: np.ndarray) -> np.ndarray | None:
        if len(ids) == 0:
            return None
        return self.candidates.candidates(q.means[ids], ids, points[:, :3])

    def _e_step(self, mixture: GaussianMixtureMap, q: MixturePosterior, points: np.ndarray,
                candidates: np.ndarray | None, frame: SufficientStatistics, best: np.ndarray,
                weight: float = 1.0) -> None:
        if candidates is None:
            best[:] = np.inf
            return
        assign_and_accumulate(points, np.ascontiguousarray(candidates), q.means, q.expected_precision,
                              q.assignment_constants(mixture.prior), q.colour_means,
                              mixture.prior.colour_precision, *frame.arrays(), best, weight)

    def _seed(self, mixture: GaussianMixtureMap, points: np.ndarray, best: np.ndarray) -> np.ndarray:
        """Seed free components on poorly explained points; returns the seeded component ids."""
        free = np.flatnonzero(~mixture.in_use)
        threshold = self.reseed_distance ** 2
        poor = np.flatnonzero(best > threshold)
        if len(free) == 0 or len(poor) == 0:
            return free[:0]
        order = mixture.rng.permutation(poor)
        seed_precision = np.linalg.inv(mixture.prior.covariance)
        seeds = choose_seeds(np.ascontiguousarray(points[:, :3]), order, best, threshold, seed_precision, len(free))
        mixture.seed_components(free[:len(seeds)], points[seeds])
        return free[:len(seeds)]

    def _record(self, report: FrameReport, mixture: GaussianMixtureMap, q: MixturePosterior,
                frame: SufficientStatistics) -> None:
        if self.record_elbo:
            report.elbo_trace.append(mixture.elbo(mixture.stats.plus(frame), q))


def _join(old: np.ndarray | None, new: np.ndarray | None) -> np.ndarray | None:
    """Candidates side by side, (1 or n, k1 + k2); a shared row is broadcast to the other's rows."""
    if old is None or new is None:
        return new if old is None else old
    rows = max(len(old), len(new))
    return np.hstack([np.broadcast_to(old, (rows, old.shape[1])), np.broadcast_to(new, (rows, new.shape[1]))])
