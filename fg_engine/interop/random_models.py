"""Random discrete POMDPs in pymdp 1.0's array layout (no batch axis), for tests and sweeps.

A `RandomPomdp` holds A, B, C, D, E, the sparse dependencies and the planning options; every table
is a proper distribution drawn from a Dirichlet, so the model passes the DSL's validation.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from fg_engine.discrete.policies import count_policies


@dataclass(frozen=True)
class Structure:
    """Sizes and dependencies of a model, without its numbers (what JAX compiles once for)."""

    num_states: tuple[int, ...]
    num_obs: tuple[int, ...]
    num_controls: tuple[int, ...]
    A_dependencies: tuple[tuple[int, ...], ...]
    B_dependencies: tuple[tuple[int, ...], ...]
    policy_len: int

    @property
    def num_policies(self) -> int:
        return count_policies(self.num_controls, self.policy_len)


@dataclass
class RandomPomdp:
    structure: Structure
    A: list[np.ndarray]
    B: list[np.ndarray]
    C: list[np.ndarray]
    D: list[np.ndarray]
    E: np.ndarray
    gamma: float
    observations: list[list[int]] = field(default_factory=list)

    def arrays(self) -> dict:
        """Keyword arguments of `fg_engine.interop.pymdp.from_arrays`."""
        s = self.structure
        return dict(A=self.A, B=self.B, C=self.C, D=self.D, E=self.E,
                    A_dependencies=[list(d) for d in s.A_dependencies],
                    B_dependencies=[list(d) for d in s.B_dependencies],
                    num_controls=list(s.num_controls), policy_len=s.policy_len, gamma=self.gamma)


def _subset(rng: np.random.Generator, n: int, must: int | None) -> tuple[int, ...]:
    """A random non-empty sorted subset of range(n), containing `must` if given."""
    chosen = set(np.flatnonzero(rng.random(n) < 0.5).tolist())
    chosen.add(int(rng.integers(n)) if must is None else must)
    return tuple(sorted(chosen))


def random_structure(rng: np.random.Generator, max_factors: int = 3, max_modalities: int = 3,
                     max_policy_len: int = 3, max_policies: int = 1000) -> Structure:
    """1..max_factors factors, 1..max_modalities modalities, sparse dependencies (each modality on
    a subset of factors, each transition on a subset containing its own factor)."""
    while True:
        nf = int(rng.integers(1, max_factors + 1))
        nm = int(rng.integers(1, max_modalities + 1))
        num_states = tuple(int(x) for x in rng.integers(2, 5, size=nf))
        num_obs = tuple(int(x) for x in rng.integers(2, 5, size=nm))
        num_controls = tuple(int(x) for x in rng.integers(1, 4, size=nf))
        if max(num_controls) == 1:
            num_controls = (2, *num_controls[1:])
        structure = Structure(num_states, num_obs, num_controls,
                              tuple(_subset(rng, nf, None) for _ in range(nm)),
                              tuple(_subset(rng, nf, f) for f in range(nf)),
                              int(rng.integers(1, max_policy_len + 1)))
        if structure.num_policies <= max_policies:
            return structure


def random_pomdp(rng: np.random.Generator, structure: Structure, steps: int = 2,
                 concentration: float = 1.0) -> RandomPomdp:
    """Dirichlet tables for `structure`, log-preferences N(0, 1), and `steps` random observations."""
    s = structure

    def dirichlet(n: int, columns: tuple[int, ...]) -> np.ndarray:
        draws = rng.dirichlet(np.full(n, concentration), size=int(np.prod(columns, dtype=int)))
        return np.moveaxis(draws.reshape(*columns, n), -1, 0)

    A = [dirichlet(no, tuple(s.num_states[d] for d in deps)) for no, deps in zip(s.num_obs, s.A_dependencies)]
    B = [dirichlet(ns, (*(s.num_states[d] for d in deps), nc))
         for ns, deps, nc in zip(s.num_states, s.B_dependencies, s.num_controls)]
    C = [rng.normal(size=no) for no in s.num_obs]
    D = [rng.dirichlet(np.ones(ns)) for ns in s.num_states]
    E = rng.dirichlet(np.ones(s.num_policies))
    obs = [[int(rng.integers(no)) for no in s.num_obs] for _ in range(steps)]
    return RandomPomdp(s, A, B, C, D, E, float(rng.uniform(0.5, 4.0)), obs)
