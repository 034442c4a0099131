"""Time one online update of the Gaussian-mixture map with one 128 x 128 RGB-D frame.

1. A synthetic room (6 x 5 x 2.5 m, eight boxes of furniture, textured colours) is ray-cast from a
   camera that walks a loop and turns, 60 degree field of view, 128 x 128 pixels, 5 mm depth noise:
   every frame is 16,384 points [x, y, z, r, g, b] in the world frame.
2. Ours: `StreamingCAVI` (one CAVI pass per frame, responsibilities over the 16 components with the
   nearest means, re-seeding included) after `--warmup` frames; mean over `--frames` frames. The
   prior component size is the map's (`--sigma` 0.05 m); `components_in_use` says how many of
   the K components the map had seeded by the end (the cost follows those, not K).
3. Peer, same run, same frames: scikit-learn's BayesianGaussianMixture on the positions, full
   covariances, `warm_start=True, max_iter=1` (one variational iteration per frame from the
   previous fit), after one initial fit; mean over `--peer-frames` frames (0: no peer, null).
Both run with one BLAS / OpenMP thread. One JSON line per K:
{"K", "ms_per_frame", "points_per_s", "peer_ms_per_frame", "components_in_use"}.
With --memory: map K = 1000 for 500 frames; one JSON line with the resident memory at frames 50
and 500 and the growth in percent.

    python examples/benchmarks/vbgs_update.py [--components 1000 5000] [--warmup 30] [--frames 20]
        [--peer-frames 3] [--sigma 0.05] [--memory]
"""
from __future__ import annotations

import argparse
import json
import time
import warnings

import numpy as np
from threadpoolctl import threadpool_limits

from fg_engine.exponential import GaussianMixtureMap, MixturePrior, StreamingCAVI

SIZE = 128


class SyntheticRoom:
    """Axis-aligned room and boxes, ray-cast by a pinhole camera (looks along -z, y up)."""

    def __init__(self, rng: np.random.Generator) -> None:
        self.room = (np.zeros(3), np.array([6.0, 5.0, 2.5]))
        self.boxes = [(np.array(lo), np.array(hi)) for lo, hi in [
            ((0.2, 0.2, 0.0), (1.8, 0.8, 0.75)), ((4.0, 0.3, 0.0), (5.8, 1.0, 0.9)), ((2.5, 2.0, 0.0), (3.5, 3.0, 0.45)),
            ((0.2, 3.5, 0.0), (0.7, 4.8, 1.8)), ((5.2, 3.0, 0.0), (5.8, 4.8, 1.2)), ((2.8, 4.4, 0.0), (4.0, 4.8, 0.8)),
            ((1.0, 2.3, 0.0), (1.4, 2.7, 1.0)), ((4.3, 2.2, 0.4), (4.9, 2.6, 0.7))]]
        self.colours = rng.uniform(0.1, 0.9, size=(len(self.boxes) + 6, 3))
        self.rng = rng
        focal = 0.5 * SIZE / np.tan(np.deg2rad(30.0))
        centres = np.arange(SIZE) + 0.5 - 0.5 * SIZE
        x, y = np.meshgrid(centres / focal, -centres / focal)
        self.camera_rays = np.stack([x, y, -np.ones_like(x)], axis=-1).reshape(-1, 3)

    def pose(self, step: int) -> tuple[np.ndarray, np.ndarray]:
        """Camera position (3,) and camera-to-world rotation (3, 3) at frame `step`."""
        phase = 2 * np.pi * step / 240
        position = np.array([3.0 + 1.5 * np.cos(phase), 2.5 + 1.2 * np.sin(phase), 1.1])
        yaw, pitch = np.deg2rad(4.0 * step), np.deg2rad(-20.0)
        forward = np.array([np.cos(pitch) * np.cos(yaw), np.cos(pitch) * np.sin(yaw), np.sin(pitch)])
        right = np.cross(forward, [0.0, 0.0, 1.0])
        right /= np.linalg.norm(right)
        up = np.cross(right, forward)
        return position, np.stack([right, up, -forward], axis=1)

    def frame(self, step: int) -> np.ndarray:
        """Points (16384, 6) of frame `step`."""
        origin, rotation = self.pose(step)
        rays = self.camera_rays @ rotation.T
        with np.errstate(divide="ignore", invalid="ignore"):
            inverse = 1.0 / rays
            lo, hi = self.room
            t_lo, t_hi = (lo - origin) * inverse, (hi - origin) * inverse
            far = np.maximum(t_lo, t_hi)                    # the ray starts inside the room
            depth = far.min(axis=1)
            axis = np.argmin(far, axis=1)                   # which wall pair; the ray's sign picks the wall
            surface = len(self.boxes) + 2 * axis + (rays[np.arange(len(rays)), axis] > 0)
            for index, (lo, hi) in enumerate(self.boxes):
                t_lo, t_hi = (lo - origin) * inverse, (hi - origin) * inverse
                enter = np.minimum(t_lo, t_hi).max(axis=1)
                leave = np.maximum(t_lo, t_hi).min(axis=1)
                hit = (enter > 0) & (enter < leave) & (enter < depth)
                depth[hit], surface[hit] = enter[hit], index
        depth = depth + self.rng.normal(scale=0.005, size=depth.shape)
        xyz = origin + rays * depth[:, None]
        texture = 0.1 * np.sign(np.sin(6 * xyz[:, 0]) * np.sin(6 * xyz[:, 1]) * np.sin(6 * xyz[:, 2]))
        rgb = np.clip(self.colours[surface] + texture[:, None], 0, 1)
        return np.hstack([xyz, rgb])


def _map(components: int, sigma: float) -> GaussianMixtureMap:
    return GaussianMixtureMap("map", components=components, prior=MixturePrior(covariance=np.eye(3) * sigma ** 2), seed=0)


def time_ours(room: SyntheticRoom, components: int, warmup: int, frames: int, sigma: float) -> tuple[float, int]:
    mixture = _map(components, sigma)
    rule = StreamingCAVI()
    samples = []
    for step in range(warmup + frames):
        points = room.frame(step)
        start = time.perf_counter()
        rule.update(mixture, points)
        if step >= warmup:
            samples.append(time.perf_counter() - start)
    return 1000.0 * float(np.mean(samples)), int(mixture.in_use.sum())


def time_peer(room: SyntheticRoom, components: int, frames: int) -> float:
    from sklearn.exceptions import ConvergenceWarning
    from sklearn.mixture import BayesianGaussianMixture
    peer = BayesianGaussianMixture(n_components=components, covariance_type="full", warm_start=True, max_iter=1,
                                   random_state=0)
    samples = []
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        peer.fit(room.frame(0)[:, :3])                      # initialisation (k-means), not timed
        for step in range(1, frames + 1):
            points = room.frame(step)[:, :3]
            start = time.perf_counter()
            peer.fit(points)
            samples.append(time.perf_counter() - start)
    return 1000.0 * float(np.mean(samples))


def resident_mb() -> float:
    with open("/proc/self/status") as status:
        for line in status:
            if line.startswith("VmRSS:"):
                return float(line.split()[1]) / 1024.0
    raise RuntimeError("no VmRSS in /proc/self/status")


def memory_growth(room: SyntheticRoom, sigma: float, components: int = 1000, frames: int = 500) -> dict:
    mixture = _map(components, sigma)
    rule = StreamingCAVI()
    marks = {}
    for step in range(1, frames + 1):
        rule.update(mixture, room.frame(step))
        if step in (50, frames):
            marks[step] = resident_mb()
    return {"K": components, "frames": frames, "rss_mb_frame_50": round(marks[50], 2),
            f"rss_mb_frame_{frames}": round(marks[frames], 2),
            "growth_percent": round(100.0 * (marks[frames] - marks[50]) / marks[50], 3),
            "components_in_use": int(mixture.in_use.sum())}


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--components", type=int, nargs="+", default=[1000, 5000])
    parser.add_argument("--warmup", type=int, default=30)
    parser.add_argument("--frames", type=int, default=20)
    parser.add_argument("--peer-frames", type=int, default=3)
    parser.add_argument("--sigma", type=float, default=0.05, help="prior component standard deviation (m)")
    parser.add_argument("--memory", action="store_true")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    with threadpool_limits(limits=1):
        if args.memory:
            print(json.dumps(memory_growth(SyntheticRoom(np.random.default_rng(args.seed)), args.sigma)), flush=True)
            return
        for components in args.components:
            ours, in_use = time_ours(SyntheticRoom(np.random.default_rng(args.seed)), components, args.warmup,
                                     args.frames, args.sigma)
            peer = (time_peer(SyntheticRoom(np.random.default_rng(args.seed)), components, args.peer_frames)
                    if args.peer_frames else None)
            print(json.dumps({"K": components, "ms_per_frame": round(ours, 2),
                              "points_per_s": round(SIZE * SIZE / (ours / 1000.0)),
                              "peer_ms_per_frame": None if peer is None else round(peer, 1),
                              "components_in_use": in_use}), flush=True)


if __name__ == "__main__":
    main()
