"""Fit the Gaussian-mixture map online to a point stream and score held-out points.

1. Read TRAIN and TEST (.npz): `points` (N, 6) float [x, y, z, r, g, b] (metres; colours in [0, 1])
   and `frame` (N,) int.
2. Fit a K-component map online, frame by frame in increasing frame order: one streaming CAVI pass
   per frame (fg_engine.exponential.StreamingCAVI), no past points kept.
3. Score TEST with the expected-parameter (plug-in) mixture, as scikit-learn's `score_samples`
   scores: `test_loglik_xyz` is the mean log density of the test positions (colour marginalised),
   `test_loglik` that of the 6-D points, nats per point. `ms_per_frame` is the mean update time.

    python examples/vbgs_fit.py --train TRAIN.npz --test TEST.npz --components K [--sigma 0.1]
        [--colour-noise 0.1] [--candidates 16] [--seed 0] [--json]
"""
from __future__ import annotations

import argparse
import json
import time

import numpy as np

from fg_engine.exponential import GaussianMixtureMap, MixturePrior, NearestComponents, StreamingCAVI


class StreamError(ValueError):
    """An npz file without the points and frames this script reads."""


def load_stream(path: str) -> tuple[np.ndarray, np.ndarray]:
    """(points (N, 6), frame (N,)) from `path`, sorted stably by frame."""
    with np.load(path) as data:
        missing = {"points", "frame"} - set(data.files)
        if missing:
            raise StreamError(f"{path} lacks {sorted(missing)}; it has {data.files}")
        points, frame = np.asarray(data["points"], dtype=float), np.asarray(data["frame"])
    if points.ndim != 2 or points.shape[1] != 6 or frame.shape != (len(points),):
        raise StreamError(f"{path}: points must be (N, 6) and frame (N,), got {points.shape} and {frame.shape}")
    if not np.isfinite(points).all():
        raise StreamError(f"{path}: points has non-finite entries")
    order = np.argsort(frame, kind="stable")
    return points[order], frame[order]


def fit_online(points: np.ndarray, frame: np.ndarray, components: int, prior: MixturePrior,
               candidates: int = 16, seed: int = 0) -> tuple[GaussianMixtureMap, int, float]:
    """The map after one pass per frame (frames in increasing order): (map, frames, ms per frame)."""
    mixture = GaussianMixtureMap("map", components=components, prior=prior, seed=seed)
    rule = StreamingCAVI(NearestComponents(candidates))
    boundaries = np.flatnonzero(np.diff(frame)) + 1
    chunks = np.split(points, boundaries) if len(points) else []
    elapsed = 0.0
    for chunk in chunks:
        start = time.perf_counter()
        rule.update(mixture, chunk)
        elapsed += time.perf_counter() - start
    return mixture, len(chunks), 1000.0 * elapsed / max(len(chunks), 1)


def run(train: str, test: str, components: int, sigma: float = 0.1, colour_noise: float = 0.1,
        candidates: int = 16, seed: int = 0) -> dict:
    train_points, train_frame = load_stream(train)
    test_points, _ = load_stream(test)
    prior = MixturePrior(covariance=np.eye(3) * sigma ** 2, colour_noise=colour_noise)
    mixture, frames, ms = fit_online(train_points, train_frame, components, prior, candidates, seed)
    fitted = mixture.plug_in()
    return {"components": components, "frames": frames, "train_points": int(len(train_points)),
            "test_loglik_xyz": float(fitted.log_density_xyz(test_points[:, :3]).mean()),
            "test_loglik": float(fitted.log_density(test_points).mean()), "ms_per_frame": ms}


def main(argv: list[str] | None = None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--train", required=True)
    parser.add_argument("--test", required=True)
    parser.add_argument("--components", type=int, required=True)
    parser.add_argument("--sigma", type=float, default=0.1, help="prior component standard deviation (m)")
    parser.add_argument("--colour-noise", type=float, default=0.1, help="fixed colour standard deviation")
    parser.add_argument("--candidates", type=int, default=16, help="components compared per point")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args(argv)
    result = run(args.train, args.test, args.components, args.sigma, args.colour_noise, args.candidates, args.seed)
    if args.json:
        print(json.dumps(result))
    else:
        for key, value in result.items():
            print(f"{key}: {value}")
    return result


if __name__ == "__main__":
    main()
