"""Expected free energy over enumerated policies, in pymdp 1.0's form (vectorised over policies).

For each policy and each future step t = 1..T: predicted states q(s_t | pi) by rolling every
transition forward under the policy's actions (mean-field over its parents), predicted outcomes
q(o_t | pi) = E_q[A], and

    neg_efe(pi) = sum_t sum_m [ q(o) . C_m  (utility)  +  H[q(o)] - E_q(s)[H[A_m]]  (state info gain) ]

with C used as given (raw log-preferences; zero for a modality without preference).
"""
from __future__ import annotations

from dataclasses import dataclass
from string import ascii_letters
from typing import Sequence

import numpy as np

from fg_engine.discrete.likelihood import Likelihood
from fg_engine.discrete.tensors import entropy_rows, log_stable
from fg_engine.discrete.transition import Transition
from fg_engine.variables import Categorical, Control


def _subscripts(table_axes: int, batch_axes: Sequence[int], keep_first: bool, selected: bool) -> str:
    """einsum for: table (k0, k1..kn[, P]) with one (P, ki) belief per batch axis -> (P[, k0])."""
    letters = ascii_letters[: table_axes]
    table = letters + ("Z" if selected else "")
    beliefs = ",".join("Z" + letters[i] for i in batch_axes)
    out = "Z" + (letters[0] if keep_first else "")
    return f"{table},{beliefs}->{out}" if beliefs else f"{table}->{out}"


@dataclass
class _RolledTransition:
    target: int                # index of the target among the planner's states
    parents: tuple[int, ...]   # indices of the parents among the planner's states
    control_columns: tuple[int, ...]
    table: np.ndarray
    spec: str


@dataclass
class _Outcome:
    deps: tuple[int, ...]
    table: np.ndarray
    entropy: np.ndarray        # H[A] per column, shape (*dep sizes)
    preference: np.ndarray | None  # (T, n_outcomes) or None
    spec_qo: str
    spec_h: str


class PolicyEvaluator:
    """Precomputed shapes and einsum strings for one planner; `neg_efe(beliefs)` does the work."""

    def __init__(self, states: Sequence[Categorical], controls: Sequence[Control],
                 transitions: Sequence[Transition], likelihoods: Sequence[Likelihood],
                 preferences: dict[str, np.ndarray], policies: np.ndarray,
                 use_utility: bool = True, use_states_info_gain: bool = True) -> None:
        index = {id(s): i for i, s in enumerate(states)}
        column = {id(c): i for i, c in enumerate(controls)}
        self.policies = policies
        self.num_states = len(states)
        self.use_utility, self.use_states_info_gain = use_utility, use_states_info_gain
        self.rolled = []
        for t in transitions:
            parents = tuple(index[id(p)] for p in t.parents)
            cols = tuple(column[id(c)] for c in t.controls)
            spec = _subscripts(1 + len(parents), range(1, 1 + len(parents)), True, bool(cols))
            self.rolled.append(_RolledTransition(index[id(t.target)], parents, cols, t.table, spec))
        horizon = policies.shape[1]
        self.outcomes = []
        for lk in likelihoods:
            deps = tuple(index[id(s)] for s in lk.variables)
            c = preferences.get(lk.port)
            if c is not None:
                c = np.broadcast_to(np.asarray(c, dtype=float), (horizon, lk.num_outcomes))
            self.outcomes.append(_Outcome(
                deps, lk.table, entropy_rows(lk.table), c,
                _subscripts(1 + len(deps), range(1, 1 + len(deps)), True, False),
                "".join(ascii_letters[: len(deps)]) + "," + ",".join("Z" + ascii_letters[i] for i in range(len(deps))) + "->Z",
            ))

    def neg_efe(self, beliefs: Sequence[np.ndarray]) -> np.ndarray:
        """beliefs: current q(s) per planner state; returns neg_efe per policy, shape (P,)."""
        num_policies, horizon, _ = self.policies.shape
        qs = [np.broadcast_to(b, (num_policies, b.size)) for b in beliefs]
        total = np.zeros(num_policies)
        for t in range(horizon):
            actions = self.policies[:, t, :]
            nxt = list(qs)
            for r in self.rolled:
                if not r.parents and not r.control_columns:
                    nxt[r.target] = np.broadcast_to(r.table, (num_policies, r.table.size))
                    continue
                table = r.table[(Ellipsis, *[actions[:, c] for c in r.control_columns])] if r.control_columns else r.table
                nxt[r.target] = np.einsum(r.spec, table, *[qs[p] for p in r.parents])
            qs = nxt
            for o in self.outcomes:
                dep_beliefs = [qs[d] for d in o.deps]
                qo = np.einsum(o.spec_qo, o.table, *dep_beliefs)
                if self.use_states_info_gain:
                    h_qo = -(qo * log_stable(qo)).sum(axis=1)
                    total += h_qo - np.einsum(o.spec_h, o.entropy, *dep_beliefs)
                if self.use_utility and o.preference is not None:
                    total += qo @ o.preference[t]
        return total
