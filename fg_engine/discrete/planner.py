"""The planner factor: a level's policy posterior from expected free energy.

q(pi) = softmax(gamma * neg_efe(pi) + ln E(pi)), over every policy of `policy_len` joint actions of
the level's controls; each control's belief becomes the first-step marginal of q(pi).

Free energy: the level's controls stand for the policy, so this factor's term is
KL[q(pi) || p(pi)] with p(pi) the prior above, minus the controls' own negative entropies (which the
graph adds for every variable); right after planning the KL is 0.
"""
from __future__ import annotations

from typing import Sequence

import numpy as np

from fg_engine.fast_call import FastCall
from fg_engine.errors import ModelError, NormalisationError, ShapeError
from fg_engine.factor import Factor
from fg_engine.discrete.efe import PolicyEvaluator
from fg_engine.discrete.likelihood import Likelihood
from fg_engine.discrete.policies import enumerate_policies
from fg_engine.discrete.posterior_kernels import draw_policy, policy_posterior
from fg_engine.discrete.tensors import log_stable
from fg_engine.discrete.transition import Transition
from fg_engine.variables import Categorical, Control


class PolicyPlanner(Factor):
    """Expected-free-energy planner over `controls`, reading the beliefs of `states`.

    policies: (num_policies, policy_len, num_controls). policy_prior E: (num_policies,).
    preferences: modality -> C, (n_outcomes,) or (policy_len, n_outcomes), raw log-preferences.
    """

    kind = "planner"
    #: the compiled kernels of the posterior and of drawing from it (for the rules' plans)
    kernels = (policy_posterior, draw_policy)

    def __init__(self, name: str, states: Sequence[Categorical], controls: Sequence[Control],
                 transitions: Sequence[Transition], likelihoods: Sequence[Likelihood],
                 preferences: dict[str, np.ndarray], *, policy_len: int = 1, gamma: float = 1.0,
                 policy_prior: np.ndarray | None = None, use_utility: bool = True,
                 use_states_info_gain: bool = True, level: str = "") -> None:
        super().__init__(name, (*states, *controls), level)
        self.states, self.controls = tuple(states), tuple(controls)
        self.transitions, self.likelihoods = tuple(transitions), tuple(likelihoods)
        self.preferences = dict(preferences)
        self.policy_len, self.gamma = policy_len, float(gamma)
        self.use_utility, self.use_states_info_gain = use_utility, use_states_info_gain
        self.policies = enumerate_policies([c.size for c in controls], policy_len)
        n = len(self.policies)
        self.policy_prior = np.full(n, 1.0 / n) if policy_prior is None else np.asarray(policy_prior, dtype=float)
        self.log_policy_prior = log_stable(self.policy_prior)
        self.evaluator = PolicyEvaluator(self.states, self.controls, self.transitions, self.likelihoods,
                                         self.preferences, self.policies, use_utility, use_states_info_gain)
        self.neg_efe: np.ndarray | None = None
        self.q_pi: np.ndarray | None = None
        self._log_p_pi: np.ndarray | None = None
        self._marginals: np.ndarray | None = None       # every control's first-step marginal, end to end
        self._first_actions = np.ascontiguousarray(self.policies[:, 0, :], dtype=np.int64)
        sizes = [c.size for c in self.controls]
        self._marginal_starts = np.concatenate([[0], np.cumsum(sizes[:-1], dtype=np.int64)]).astype(np.int64)
        self._marginal_size = int(sum(sizes))
        self._posterior, self._draw = FastCall(policy_posterior), FastCall(draw_policy)
        self._draw_scratch = np.empty(len(self.policies))

    @property
    def num_policies(self) -> int:
        return len(self.policies)

    def plan(self) -> np.ndarray:
        """Evaluate every policy under the current state beliefs; set q(pi) and the controls' beliefs."""
        neg_efe = self.evaluator.neg_efe([s.probs for s in self.states])
        self.set_policy_posterior(neg_efe)
        return self.q_pi

    def set_policy_posterior(self, neg_efe: np.ndarray) -> None:
        """q(pi) from given neg_efe (shared by the fused plan), and the first-step marginals."""
        neg_efe = np.ascontiguousarray(neg_efe, dtype=np.float64)
        if neg_efe.shape != (self.num_policies,):
            raise ShapeError(f"planner {self.name!r}: neg_efe has shape {neg_efe.shape}, "
                             f"expected ({self.num_policies},)")
        n = self.num_policies
        q_pi, log_p_pi, marginals = np.empty(n), np.empty(n), np.empty(self._marginal_size)
        self._posterior(neg_efe, self.log_policy_prior, float(self.gamma), self._first_actions, self._marginal_starts,
                        q_pi, log_p_pi, marginals)
        self.neg_efe, self.q_pi, self._log_p_pi, self._marginals = neg_efe, q_pi, log_p_pi, marginals
        for column, control in enumerate(self.controls):
            control.probs = self._marginal(column)

    def _marginal(self, column: int) -> np.ndarray:
        start = self._marginal_starts[column]
        return self._marginals[start:start + self.controls[column].size]

    def action_marginal(self, column: int) -> np.ndarray:
        """q(u_c = k) = sum of q(pi) over policies whose first action on control `column` is k
        (computed with q(pi), by `policy_posterior`)."""
        if self.q_pi is None:
            raise ModelError(f"planner {self.name!r} has not planned yet: no q(pi) to take marginals of")
        return self._marginal(column).copy()

    def draw(self, rng: np.random.Generator, alpha: float = 1.0) -> int:
        """A policy index drawn from softmax(alpha ln q(pi)) with one uniform of `rng`: the policy
        `rng.choice(num_policies, p=that softmax)` would draw (about 2 us instead of 27 at 64 policies)."""
        if self.q_pi is None:
            raise ModelError(f"planner {self.name!r} has not planned yet: no q(pi) to draw a policy from")
        index = self._draw(self.q_pi, float(alpha), rng.random(), self._draw_scratch)
        if index < 0:
            raise NormalisationError(f"planner {self.name!r}: q(pi) holds a NaN or no positive entry "
                                     f"(alpha {alpha}): no policy can be drawn")
        return int(index)

    def first_actions(self, policy: int) -> dict[str, int]:
        return {c.name: int(self.policies[policy, 0, i]) for i, c in enumerate(self.controls)}

    def energy(self) -> float:
        controls_neg_entropy = sum(c.neg_entropy() for c in self.controls)
        if self.q_pi is None:
            return -controls_neg_entropy
        q = self.q_pi
        kl = float(np.sum(q * (log_stable(q) - self._log_p_pi)))
        return kl - controls_neg_entropy
