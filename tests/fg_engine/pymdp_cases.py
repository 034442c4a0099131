"""Shared cases of the pymdp agreement tests: fixed structures, random models, the comparison."""
from __future__ import annotations

import numpy as np

from fg_engine.interop.random_models import Structure, random_pomdp

TOL = 1e-5
MODELS_PER_STRUCTURE = 9

STRUCTURES = [
    Structure((3,), (4,), (3,), ((0,),), ((0,),), 3),
    Structure((3, 2), (3, 4), (2, 3), ((0,), (0, 1)), ((0,), (0, 1)), 2),
    Structure((2, 3, 2), (3, 2, 4), (2, 1, 3), ((0, 2), (1,), (0, 1, 2)), ((0, 1), (1,), (0, 2)), 1),
    Structure((4, 3), (2,), (3, 3), ((1,),), ((0,), (0, 1)), 3),
    Structure((2, 2, 3), (4, 3), (2, 2, 2), ((0, 1), (2,)), ((0,), (1, 2), (2,)), 2),
    Structure((3,), (2, 3, 2), (2,), ((0,), (0,), (0,)), ((0,),), 1),
]


def models(structure: Structure, seed: int):
    rng = np.random.default_rng(seed)
    return [random_pomdp(rng, structure, steps=2, concentration=float(rng.choice([0.5, 1.0, 4.0])))
            for _ in range(MODELS_PER_STRUCTURE)]


def assert_step_agrees(ours: dict, theirs: dict) -> None:
    for q, rq in zip(ours["qs"], theirs["qs"], strict=True):
        np.testing.assert_allclose(q, rq, rtol=0, atol=TOL)
    np.testing.assert_allclose(ours["q_pi"], theirs["q_pi"], rtol=0, atol=TOL)
    np.testing.assert_allclose(ours["neg_efe"], theirs["neg_efe"], rtol=0, atol=TOL)
