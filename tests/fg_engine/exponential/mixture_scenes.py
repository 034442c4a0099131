"""Synthetic data for the mixture tests: known Gaussian mixtures and a multi-view scene."""
from __future__ import annotations

import numpy as np


def known_mixture(rng: np.random.Generator, points_per_component: int = 2000):
    """Four well-separated anisotropic components with distinct colours.
    Returns points (n, 6), true means (4, 3), true covariances (4, 3, 3)."""
    means = np.array([[0.0, 0.0, 0.0], [1.5, 0.0, 0.2], [0.0, 1.5, 0.6], [1.5, 1.5, 1.2]])
    shape = np.random.default_rng(7)
    covariances = np.array([(a := shape.normal(size=(3, 3)) * 0.1) @ a.T + 0.002 * np.eye(3) for _ in means])
    colours = np.array([[0.9, 0.1, 0.1], [0.1, 0.9, 0.1], [0.1, 0.1, 0.9], [0.8, 0.8, 0.2]])
    parts = []
    for mean, cov, colour in zip(means, covariances, colours):
        xyz = rng.multivariate_normal(mean, cov, size=points_per_component)
        rgb = np.clip(colour + rng.normal(scale=0.03, size=(points_per_component, 3)), 0, 1)
        parts.append(np.hstack([xyz, rgb]))
    points = np.vstack(parts)
    return points[rng.permutation(len(points))], means, covariances


def multi_view_scene(rng: np.random.Generator, views: int = 4, points_per_view: int = 1500):
    """Six objects (anisotropic Gaussian blobs, some flat) seen from `views` directions around the
    scene; each view samples only the objects on its side (a partial view). Returns points (n, 6)
    and frame (n,) in view order."""
    layout = np.random.default_rng(42)
    centres = np.array([[0, 0, 0.3], [1.5, 0, 0.5], [0, 1.5, 0.8], [1.5, 1.5, 0.2], [0.75, 0.75, 1.2], [2.5, 0.7, 0.6]])
    covariances = np.array([(a := layout.normal(size=(3, 3)) * 0.15) @ a.T + 0.001 * np.eye(3) for _ in centres])
    colours = layout.uniform(size=(len(centres), 3))
    points, frames = [], []
    for view in range(views):
        angle = 2 * np.pi * view / views
        direction = np.array([np.cos(angle), np.sin(angle), 0.0])
        visible = np.flatnonzero((centres - centres.mean(axis=0)) @ direction > -0.6)
        which = np.sort(rng.choice(visible, size=points_per_view))
        xyz = np.vstack([rng.multivariate_normal(centres[k], covariances[k], size=int((which == k).sum()))
                         for k in range(len(centres))])
        rgb = np.clip(colours[which] + rng.normal(scale=0.03, size=(points_per_view, 3)), 0, 1)
        points.append(np.hstack([xyz, rgb]))
        frames.append(np.full(points_per_view, view))
    return np.vstack(points), np.concatenate(frames)
