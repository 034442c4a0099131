"""A pymdp 1.0-shaped facade over a DSL model: `from_arrays(A, B, ...)`.

The arrays are laid out as pymdp 1.0's, without its batch axis:

    A[m]: (num_obs[m], *num_states[A_dependencies[m]])
    B[f]: (num_states[f], *num_states[B_dependencies[f]], num_controls[f])
    C[m]: (num_obs[m],) or (policy_len, num_obs[m]), raw log-preferences (default 1/num_obs[m],
          pymdp's default); D[f]: (num_states[f],) (default uniform); E: (num_policies,)

The facade declares one level through the same DSL calls a user makes (state `s{f}`, control
`u{f}`, modality `o{m}`), installs pymdp's schedule on it (parallel fixed point from uniform
beliefs for exactly `num_iter` sweeps, planning without acting) and runs it with the scheduler,
which runs it as a fused plan (pass `lowerings=Lowerings()` for the general rules).
This is an adapter, not a second engine.
"""
from __future__ import annotations

from typing import Sequence

import numpy as np

from fg_engine.dsl import Model
from fg_engine.errors import ModelError, ShapeError
from fg_engine.graph import Graph
from fg_engine.lowering import Lowerings
from fg_engine.scheduler import Scheduler
from fg_engine.discrete.factors import StatePrior
from fg_engine.discrete.inference import ParallelFixedPoint
from fg_engine.discrete.planner import PolicyPlanner
from fg_engine.discrete.planning import PlanActions
from fg_engine.discrete.selection import MostProbablePolicy, SampledPolicy
from fg_engine.discrete.transition import Transition
from fg_engine.variables import Categorical, Control

LEVEL = "agent"


def declare(A: Sequence[np.ndarray], B: Sequence[np.ndarray], C=None, D=None, E=None, *,
            A_dependencies=None, B_dependencies=None, num_controls=None, policy_len: int = 1,
            gamma: float = 1.0, use_utility: bool = True, use_states_info_gain: bool = True) -> Model:
    """The DSL model for pymdp-layout arrays (see the module docstring for the layout)."""
    A, B = [np.asarray(a, dtype=float) for a in A], [np.asarray(b, dtype=float) for b in B]
    num_factors = len(B)
    B_dependencies = [[f] for f in range(num_factors)] if B_dependencies is None else B_dependencies
    A_dependencies = [list(range(num_factors)) for _ in A] if A_dependencies is None else A_dependencies
    if len(B_dependencies) != num_factors or len(A_dependencies) != len(A):
        raise ShapeError("pymdp model: one dependency list per B (factor) and per A (modality) is needed")
    sizes = [b.shape[0] for b in B]
    controls = [b.shape[-1] for b in B]
    if num_controls is not None and list(num_controls) != controls:
        raise ShapeError(f"pymdp model: num_controls {list(num_controls)} disagree with B's last axes {controls}")
    C = [np.ones(a.shape[0]) / a.shape[0] for a in A] if C is None else C
    m = Model("pymdp")
    with m.level(LEVEL):
        s = [m.categorical(f"s{f}", n, prior=None if D is None else D[f]) for f, n in enumerate(sizes)]
        u = [m.control(f"u{f}", n) for f, n in enumerate(controls)]
        for f, b in enumerate(B):
            m.transition(s[f], given=[s[d] for d in B_dependencies[f]], by=(u[f],), table=b)
        for i, a in enumerate(A):
            m.likelihood(f"o{i}", of=[s[d] for d in A_dependencies[i]], table=a)
            m.preference(f"o{i}", log_c=C[i])
        m.planner(policy_len=policy_len, gamma=gamma, policy_prior=E, use_utility=use_utility,
                  use_states_info_gain=use_states_info_gain)
    return m


class PymdpFacade:
    """pymdp's agent loop over a graph: infer_states, infer_policies, sample_action,
    update_empirical_prior. Beliefs live in the graph's variables."""

    def __init__(self, model: Model, num_iter: int = 16, lowerings: Lowerings | None = None) -> None:
        if isinstance(num_iter, bool) or not isinstance(num_iter, (int, np.integer)) or num_iter < 1:
            raise ModelError(f"pymdp facade: num_iter must be a positive integer, got {num_iter!r}")
        self.model, self.num_iter = model, int(num_iter)
        self.graph: Graph = model.build()
        level = self.graph.level(LEVEL)
        level.rules[Categorical] = ParallelFixedPoint(int(num_iter), time=None)
        level.rules[Control] = PlanActions(selection=None)
        self.scheduler = Scheduler(self.graph, lowerings=lowerings, record_free_energy=False)
        variables = self.graph.level_variables(LEVEL)
        self.states = [v for v in variables if type(v) is Categorical]
        self.controls = [v for v in variables if isinstance(v, Control)]
        self.ports = [p for p in self.graph.ports()]
        factors = self.graph.factors
        self.priors: list[StatePrior] = [factors[f"D[{s.name}]"] for s in self.states]
        self.transitions: list[Transition] = [factors[f"B[{s.name}]"] for s in self.states]
        self.planner: PolicyPlanner = factors[f"planner[{LEVEL}]"]

    def compile(self) -> "PymdpFacade":
        """Kept for older callers: the level already runs as a fused plan by default."""
        return self

    @property
    def policies(self) -> np.ndarray:
        """(num_policies, policy_len, num_factors), in pymdp.control.construct_policies' order."""
        return self.planner.policies

    def infer_states(self, obs: Sequence[int]) -> list[np.ndarray]:
        """Posterior over each factor given one observation index per modality."""
        if len(obs) != len(self.ports):
            raise ShapeError(f"pymdp facade: {len(obs)} observations for {len(self.ports)} modalities")
        for port, o in zip(self.ports, obs):
            self.graph.observe(port, int(o))
        self.scheduler.run_level(LEVEL, only=Categorical)
        return [s.probs.copy() for s in self.states]

    def infer_policies(self) -> tuple[np.ndarray, np.ndarray]:
        """(q_pi, neg_efe), each (num_policies,), under the current state posteriors."""
        self.scheduler.run_level(LEVEL, only=Control)
        return self.planner.q_pi.copy(), self.planner.neg_efe.copy()

    def sample_action(self, rng: np.random.Generator | None = None, alpha: float = 1.0) -> np.ndarray:
        """First action of the most probable policy (pymdp's deterministic, sampling_mode='full'),
        or, given `rng`, of a policy drawn from softmax(alpha ln q_pi) (its stochastic mode)."""
        selection = MostProbablePolicy() if rng is None else SampledPolicy(rng, alpha)
        chosen = selection.select(self.planner)
        for control in self.controls:
            control.value = chosen[control.name]
        return np.array([chosen[c.name] for c in self.controls], dtype=np.int64)

    def update_empirical_prior(self, action: Sequence[int]) -> list[np.ndarray]:
        """Next step's prior per factor: each B[f][..., action[f]] applied to the current posteriors."""
        if len(action) != len(self.controls):
            raise ShapeError(f"pymdp facade: {len(action)} actions for {len(self.controls)} factors")
        actions = {c.name: int(a) for c, a in zip(self.controls, action)}
        predicted = [t.predict(actions) for t in self.transitions]
        for prior, p in zip(self.priors, predicted):
            prior.reset(p)
        return [p.copy() for p in predicted]


def from_arrays(A, B, C=None, D=None, E=None, *, A_dependencies=None, B_dependencies=None,
                num_controls=None, policy_len: int = 1, gamma: float = 1.0, num_iter: int = 16,
                use_utility: bool = True, use_states_info_gain: bool = True,
                lowerings: Lowerings | None = None) -> PymdpFacade:
    """A facade over the DSL model of pymdp-layout arrays (see the module docstring); the two
    switches are pymdp's Agent options of the same names; lowerings: see `Scheduler`."""
    model = declare(A, B, C, D, E, A_dependencies=A_dependencies, B_dependencies=B_dependencies,
                    num_controls=num_controls, policy_len=policy_len, gamma=gamma, use_utility=use_utility,
                    use_states_info_gain=use_states_info_gain)
    return PymdpFacade(model, num_iter, lowerings)
