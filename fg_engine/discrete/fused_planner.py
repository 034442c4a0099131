"""A planner packed for the fused expected-free-energy kernel (`fused_efe.neg_efe`).

Besides packing tables, it contracts the likelihoods over the policy-independent factors once per
planning step: a factor whose transition takes no choice (no control with more than one action)
and whose parents are all policy-independent has the same predicted belief under every policy, so
each likelihood over it is summed against that belief before the policy loop (exact, it only
reorders sums) and the loop works on the smaller table.
"""
from __future__ import annotations

import numpy as np

from fg_engine.graph import Graph
from fg_engine.level import Level, UpdateRule
from fg_engine.discrete.packing import StateLayout, dependency_table
from fg_engine.discrete.planner import PolicyPlanner
from fg_engine.discrete.selection import ActionSelection, act
from fg_engine.discrete.tensors import entropy_rows
from fg_engine.discrete.transition import Transition

INT = np.int64


def _offsets(lengths: list[int]) -> np.ndarray:
    return np.concatenate([[0], np.cumsum(lengths)[:-1]]).astype(INT) if lengths else np.zeros(0, dtype=INT)


def with_identities(planner: PolicyPlanner) -> list[Transition]:
    """The planner's transitions, plus an identity for each state without one (it keeps its belief)."""
    transitions = list(planner.transitions)
    covered = {id(t.target) for t in transitions}
    transitions += [Transition(f"identity[{s.name}]", s, (s,), (), np.eye(s.size))
                    for s in planner.states if id(s) not in covered]
    return transitions


def policy_independent(transitions: list[Transition]) -> set[int]:
    """ids of the states whose predicted belief is the same under every policy."""
    free = {id(t.target) for t in transitions if all(c.size == 1 for c in t.controls)}
    changed = True
    while changed:
        changed = False
        for t in transitions:
            if id(t.target) in free and any(id(p) not in free for p in t.parents):
                free.discard(id(t.target))
                changed = True
    return free


def _configurations_by_kept(likelihood, free_axes: list[int]) -> np.ndarray:
    """(kept configurations * free configurations,): the C-order configuration index of the
    likelihood's states for each (kept part k, free part f), k major, each part in C order."""
    sizes = [v.size for v in likelihood.variables]
    kept_axes = [i for i in range(len(sizes)) if i not in free_axes]
    grid = np.indices(sizes).transpose(*[1 + i for i in kept_axes], *[1 + i for i in free_axes], 0)
    return np.ravel_multi_index(tuple(grid.reshape(-1, len(sizes)).T), sizes).astype(INT)


class PackedPlanner:
    """A planner's transitions, likelihoods, preferences and policies in flat arrays."""

    def __init__(self, planner: PolicyPlanner, layout: StateLayout) -> None:
        import fg_engine.discrete.fused_efe as fused_efe  # numba is imported on first use only
        import fg_engine.discrete.fused_kernels as fused_kernels

        self.kernels, self.efe = fused_kernels, fused_efe
        self.planner, self.layout = planner, layout
        start = layout.start
        transitions = with_identities(planner)
        column = {id(c): i for i, c in enumerate(planner.controls)}
        P, T = planner.policies.shape[:2]
        self.horizon = T
        self.policy_cols = np.zeros((P, T, len(transitions)), dtype=INT)
        b_parts = []
        for r, t in enumerate(transitions):
            csizes = [c.size for c in t.controls]
            if t.controls:
                cols = [planner.policies[:, :, column[id(c)]] for c in t.controls]
                self.policy_cols[:, :, r] = np.ravel_multi_index(cols, csizes)
            table = t.table.reshape(t.target.size, -1, int(np.prod(csizes, dtype=INT)))
            b_parts.append(np.transpose(table, (2, 0, 1)).ravel())
        self.t_target_start = np.asarray([start(t.target) for t in transitions], dtype=INT)
        self.t_target_size = np.asarray([t.target.size for t in transitions], dtype=INT)
        self.t_par_len = np.asarray([int(np.prod([p.size for p in t.parents], dtype=INT)) for t in transitions], dtype=INT)
        self.t_par_start = _offsets(list(self.t_par_len))
        self.t_npar = np.asarray([len(t.parents) for t in transitions], dtype=INT)
        self.t_ncols = np.asarray([int(np.prod([c.size for c in t.controls], dtype=INT)) for t in transitions], dtype=INT)
        self.transition_of = {id(t.target): r for r, t in enumerate(transitions)}
        self.t_dstart, self.t_dsize = dependency_table([[(start(p), p.size) for p in t.parents] for t in transitions])
        self.b_flat = np.concatenate(b_parts)
        self.t_b_start = _offsets([len(b) for b in b_parts])
        self._pack_likelihoods(transitions, start, T)
        self._pack_folds()
        self.out = np.zeros(P)
        self.scratch = fused_efe.EfeScratch(layout.beliefs().size, T, self.t_par_len, self.t_ncols, self.t_target_size,
                                            self.a_len, self.a_nobs, self.a_ndeps, self.a_dsize, self.a_dtrans).buffers()

    def _pack_likelihoods(self, transitions: list[Transition], start, T: int) -> None:
        free = policy_independent(transitions)
        self.free_transitions = [t for t in transitions if id(t.target) in free]
        likelihoods = list(self.planner.likelihoods)
        self.reductions = []   # (modality index, free axes, the free states) for reduced modalities
        kept, a_sizes, h_sizes, a_stride, h_stride = [], [], [], [], []
        for m, lk in enumerate(likelihoods):
            axes = [i for i, v in enumerate(lk.variables) if id(v) in free]
            keep = [v for v in lk.variables if id(v) not in free]
            kept.append(keep)
            j = int(np.prod([v.size for v in keep], dtype=INT))
            reduced = bool(axes)
            if reduced:
                self.reductions.append((m, axes, [lk.variables[i] for i in axes], _configurations_by_kept(lk, axes)))
            a_stride.append(lk.num_outcomes * j if reduced else 0)
            h_stride.append(j if reduced else 0)
            a_sizes.append(lk.num_outcomes * j * (T if reduced else 1))
            h_sizes.append(j * (T if reduced else 1))
        self.a_len = np.asarray([int(np.prod([v.size for v in k], dtype=INT)) for k in kept], dtype=INT)
        self.a_dstart, self.a_dsize = dependency_table([[(start(v), v.size) for v in k] for k in kept])
        self.a_ndeps = np.asarray([len(k) for k in kept], dtype=INT)
        self.a_dtrans = dependency_table([[(self.transition_of[id(v)], 1) for v in k] for k in kept])[0]
        self.a_nobs = np.asarray([lk.num_outcomes for lk in likelihoods], dtype=INT)
        self.a_start, self.h_start = _offsets(a_sizes), _offsets(h_sizes)
        self.a_tstride, self.h_tstride = np.asarray(a_stride, dtype=INT), np.asarray(h_stride, dtype=INT)
        self.a_flat, self.h_flat = np.zeros(sum(a_sizes)), np.zeros(sum(h_sizes))
        self.entropies = [entropy_rows(lk.table) for lk in likelihoods]
        for m, lk in enumerate(likelihoods):
            if not self.a_tstride[m]:
                self.a_flat[self.a_start[m]:self.a_start[m] + a_sizes[m]] = lk.table.ravel()
                self.h_flat[self.h_start[m]:self.h_start[m] + h_sizes[m]] = self.entropies[m].ravel()
        outcomes = self.planner.evaluator.outcomes
        c_parts = [np.zeros((T, lk.num_outcomes)) if o.preference is None else np.asarray(o.preference, dtype=float)[:T]
                   for lk, o in zip(likelihoods, outcomes)]
        self.c_flat = np.concatenate([c.ravel() for c in c_parts]) if c_parts else np.zeros(0)
        self.c_start = _offsets([c.size for c in c_parts])
        self._pack_reductions(transitions, start, free)

    def _pack_folds(self) -> None:
        """The last step's folds (fused_efe's module docstring): a transition is folded when every
        modality over its target has that target as its one, unreduced dependency, and folding
        costs fewer products than predicting the target and then its outcomes."""
        num_trans, num_mod = len(self.t_target_size), len(self.a_nobs)
        users, foldable = [[] for _ in range(num_trans)], [True] * num_trans
        for m in range(num_mod):
            deps = [int(self.a_dtrans[m, b]) for b in range(self.a_ndeps[m])]
            for r in deps:
                users[r].append(m)
                foldable[r] &= len(deps) == 1 and not self.a_tstride[m]
        self.fold = np.zeros((self.horizon, num_trans + num_mod), dtype=INT)   # last row: transitions, modalities
        parts = [np.zeros(0)] * (2 * num_mod)                             # per modality: A B_c, H[A] B_c
        for r in range(num_trans):
            target, parents, cols = int(self.t_target_size[r]), int(self.t_par_len[r]), int(self.t_ncols[r])
            outcomes = sum(int(self.a_nobs[m]) for m in users[r])
            if not users[r] or not foldable[r] or outcomes * parents >= target * parents + outcomes * target:
                continue                   # (A B_c) w costs no fewer products than B_c w, then A
            self.fold[-1, r] = 1
            B = self.b_flat[self.t_b_start[r]:self.t_b_start[r] + cols * target * parents].reshape(cols, target, parents)
            for m in users[r]:
                no = int(self.a_nobs[m])
                A = self.a_flat[self.a_start[m]:self.a_start[m] + no * target].reshape(no, target)
                entropy = self.h_flat[self.h_start[m]:self.h_start[m] + target]
                self.fold[-1, num_trans + m] = 1
                parts[2 * m], parts[2 * m + 1] = (A @ B).ravel(), (entropy @ B).ravel()
        self.f_flat = np.concatenate([np.zeros(0), *parts])
        self.f_start = _offsets([part.size for part in parts]).reshape(num_mod, 2)

    def _pack_reductions(self, transitions: list[Transition], start, free: set[int]) -> None:
        """Flat arrays of the reductions for `fused_kernels.reduce_free`."""
        likelihoods = self.planner.likelihoods
        self.free_r = np.asarray([r for r, t in enumerate(transitions) if id(t.target) in free], dtype=INT)
        red = self.reductions
        self.r_mod = np.asarray([m for m, *_ in red], dtype=INT)
        self.r_nobs = np.asarray([likelihoods[m].num_outcomes for m, *_ in red], dtype=INT)
        self.r_len = np.asarray([likelihoods[m].table[0].size for m, *_ in red], dtype=INT)
        tables = [likelihoods[m].table.ravel() for m, *_ in red]
        entropies = [self.entropies[m].ravel() for m, *_ in red]
        self.r_table_flat = np.concatenate(tables) if tables else np.zeros(0)
        self.r_h_flat = np.concatenate(entropies) if entropies else np.zeros(0)
        self.r_table_start, self.r_h_start = _offsets([t.size for t in tables]), _offsets([h.size for h in entropies])
        self.r_map_start = _offsets(list(self.r_len))
        self.config_of = np.concatenate([c for *_, c in red]) if red else np.zeros(0, INT)
        self.r_fdstart, self.r_fdsize = dependency_table([[(start(s), s.size) for s in states] for _, _, states, *_ in red])
        self.r_nfree = np.asarray([len(states) for _, _, states, *_ in red], dtype=INT)
        width = max([1, *self.t_par_len[self.free_r], *self.r_len])
        n = self.layout.length
        self.reduce_scratch = (np.empty(n), np.empty(n), np.empty(int(width)))   # q, qn, w of reduce_free

    def _reduce(self) -> None:
        """Roll the policy-independent states forward and contract their likelihoods, per step."""
        if not self.reductions:
            return
        p = self
        self.kernels.reduce_free(self.layout.beliefs(), p.free_r, p.t_target_start, p.t_target_size, p.t_par_len, p.t_npar,
                            p.t_dstart, p.t_dsize, p.t_b_start, p.b_flat, p.r_mod, p.r_nobs, p.r_table_start,
                            p.r_table_flat, p.r_h_start, p.r_h_flat, p.r_map_start, p.r_len, p.config_of,
                            p.r_fdstart, p.r_fdsize, p.r_nfree, p.a_start, p.a_tstride, p.a_len, p.h_start,
                            p.h_tstride, p.horizon, p.a_flat, p.h_flat, *p.reduce_scratch)

    def neg_efe(self) -> np.ndarray:
        """neg_efe per policy under the current beliefs, with the switches the general evaluator uses."""
        self._reduce()
        p, evaluator = self, self.planner.evaluator
        self.efe.neg_efe(self.layout.beliefs(), p.policy_cols, p.t_target_start, p.t_target_size, p.t_par_start,
                         p.t_par_len, p.t_npar, p.t_dstart, p.t_dsize, p.t_b_start, p.b_flat, p.t_ncols, p.a_start,
                         p.a_tstride, p.a_nobs, p.a_len, p.a_ndeps, p.a_dstart, p.a_dsize, p.a_dtrans, p.h_start,
                         p.h_tstride, p.h_flat, p.a_flat, p.c_flat, p.c_start, evaluator.use_utility,
                         evaluator.use_states_info_gain, p.fold, p.f_start, p.f_flat, p.out, *p.scratch)
        return p.out.copy()


class FusedPlanning(UpdateRule):
    """`PlanActions` with the expected free energy of every packed planner from the fused kernel;
    `general` planners (those without a lowering) plan on the general path beside them."""

    def __init__(self, planners: list[PackedPlanner], general: list[PolicyPlanner],
                 selection: ActionSelection | None) -> None:
        self.planners, self.general, self.selection = planners, general, selection

    def compiled_kernels(self) -> tuple:
        # reduce_free runs only for a planner with policy-independent reductions (PackedPlanner._reduce)
        return PolicyPlanner.kernels + tuple(
            kernel for packed in self.planners
            for kernel in (packed.efe.neg_efe,) + ((packed.kernels.reduce_free,) if packed.reductions else ()))

    def sweep(self, graph: Graph, level: Level, variables: list) -> None:
        for packed in self.planners:
            packed.planner.set_policy_posterior(packed.neg_efe())
            act(self.selection, packed.planner)
        for planner in self.general:
            planner.plan()
            act(self.selection, planner)
