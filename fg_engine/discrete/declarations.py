"""Validation and normalisation of what the DSL is given, one function per kind of declaration.

Each function checks a user's table against the variables it is declared over and raises the
ModelError family with a message naming the variable, modality, factor or level at fault. The DSL
(`fg_engine.dsl`) calls these and builds factors from what they return.
"""
from __future__ import annotations

from typing import Sequence

import numpy as np

from fg_engine.errors import DuplicateNameError, InvalidEntryError, ModelError, ShapeError
from fg_engine.discrete.likelihood import Likelihood
from fg_engine.discrete.planner import PolicyPlanner
from fg_engine.discrete.policies import count_policies
from fg_engine.discrete.transition import Transition
from fg_engine.discrete.validation import as_table, check_finite, check_shape, probability_table
from fg_engine.variables import Categorical, Control, Variable

#: a planner enumerating more policies than this is refused at declaration (memory, time)
MAX_POLICIES = 100_000


def state_names(name: str, states: int | Sequence[str]) -> tuple[str, ...]:
    """Named states as given, or "0".."n-1" for an integer count."""
    if isinstance(states, (int, np.integer)) and not isinstance(states, bool):
        if states < 1:
            raise ModelError(f"{name!r} needs at least one state, got {states}")
        return tuple(str(i) for i in range(int(states)))
    if isinstance(states, str):
        raise ModelError(f"{name!r}: states must be a count or a sequence of names, not the string {states!r}")
    names = tuple(states)
    if not names:
        raise ModelError(f"{name!r} needs at least one state")
    if not all(isinstance(s, str) and s for s in names):
        raise ModelError(f"{name!r}: state names must be non-empty strings, got {names}")
    repeated = sorted({s for s in names if names.count(s) > 1})
    if repeated:
        raise DuplicateNameError(f"{name!r} names the state(s) {repeated} more than once")
    return names


def likelihood_table(modality: str, states: Sequence[Categorical], table: object,
                     outcomes: int | Sequence[str] | None) -> tuple[np.ndarray, tuple[str, ...]]:
    """A: (n_outcomes, *state sizes), columns summing to 1; returns it with the outcome names."""
    what = f"likelihood {modality!r}"
    if len(set(map(id, states))) != len(states):
        raise ModelError(f"{what} lists a state twice: {[s.name for s in states]}")
    array = as_table(table, what)
    sizes = tuple(s.size for s in states)
    if array.ndim != 1 + len(sizes) or array.shape[1:] != sizes:
        axes = ", ".join(f"{s.name}={s.size}" for s in states)
        raise ShapeError(f"{what}: table has shape {array.shape}, expected (n_outcomes, {axes})")
    names = None if outcomes is None else state_names(f"outcomes of {modality!r}", outcomes)
    if names is not None and len(names) != array.shape[0]:
        raise ShapeError(f"{what}: {len(names)} outcome names for a table with {array.shape[0]} outcomes")
    if array.shape[0] < 1:
        raise ShapeError(f"{what}: table has no outcomes")
    probability_table(array, array.shape, what, "outcomes first")
    return array, names if names is not None else tuple(str(i) for i in range(array.shape[0]))


def transition_table(what: str, target: Categorical, listed: Sequence[Variable],
                     table: object) -> tuple[np.ndarray, tuple[Categorical, ...], tuple[Control, ...]]:
    """B with axes (target', *listed) in the order given, reordered to (target', *states, *controls).

    `listed` may mix states and controls; each appears at most once.
    """
    if table is None:
        raise ModelError(f"{what} needs a table")
    if len(set(map(id, listed))) != len(listed):
        raise ModelError(f"{what} lists a variable twice: {[v.name for v in listed]}")
    array = as_table(table, what)
    for v in listed:
        if not isinstance(v, Categorical):
            raise ModelError(f"{what}: {v.name!r} is a {type(v).__name__}, not a categorical state or control")
    expected = (target.size, *(v.size for v in listed))
    axes = ", ".join([f"{target.name}'={target.size}"] + [f"{v.name}={v.size}" for v in listed])
    check_shape(array, expected, what, axes)
    probability_table(array, expected, what, axes)
    state_axes = [i for i, v in enumerate(listed) if not isinstance(v, Control)]
    control_axes = [i for i, v in enumerate(listed) if isinstance(v, Control)]
    order = [0] + [1 + i for i in state_axes] + [1 + i for i in control_axes]
    parents = tuple(listed[i] for i in state_axes)
    controls = tuple(listed[i] for i in control_axes)
    return np.ascontiguousarray(np.transpose(array, order)), parents, controls


def preference_table(modality: str, num_outcomes: int, log_c: object) -> np.ndarray:
    """C: raw log-preferences, (n_outcomes,) or (horizon, n_outcomes); finite."""
    what = f"preference over {modality!r}"
    array = as_table(log_c, what)
    if array.ndim not in (1, 2) or array.shape[-1] != num_outcomes:
        raise ShapeError(f"{what}: table has shape {array.shape}, expected ({num_outcomes},) "
                         f"or (horizon, {num_outcomes})")
    check_finite(array, what)
    return array


def link_table(control: Control, state: Categorical, priors: object) -> np.ndarray:
    """(n_states, n_actions): column k is the prior over `state` that action k of `control` stands for."""
    what = f"link from {control.name!r} to {state.name!r}"
    axes = f"{state.name}={state.size}, {control.name}={control.size}"
    return probability_table(priors, (state.size, control.size), what, axes)


def planner(level: str, states: Sequence[Categorical], controls: Sequence[Control],
            transitions: Sequence[Transition], likelihoods: Sequence[Likelihood],
            preferences: dict[str, np.ndarray], options: dict) -> PolicyPlanner:
    """The level's planner factor from its declarations and `Model.planner` options."""
    name = f"planner[{level}]"
    policy_len = options.get("policy_len", 1)
    if isinstance(policy_len, bool) or not isinstance(policy_len, (int, np.integer)) or policy_len < 1:
        raise ModelError(f"{name}: policy_len must be a positive integer, got {policy_len!r}")
    gamma = options.get("gamma", 1.0)
    if not isinstance(gamma, (int, float, np.floating, np.integer)) or not np.isfinite(gamma) or gamma < 0:
        raise InvalidEntryError(f"{name}: gamma must be a finite number >= 0, got {gamma!r}")
    num_policies = count_policies([c.size for c in controls], int(policy_len))
    if num_policies > MAX_POLICIES:
        raise ModelError(f"{name}: {num_policies} policies exceed the limit of {MAX_POLICIES}")
    driven = {id(c) for t in transitions for c in t.controls}
    for control in controls:
        if id(control) not in driven:
            raise ModelError(f"{name}: control {control.name!r} drives no transition")
    for modality, c in preferences.items():
        if c.ndim == 2 and c.shape[0] < policy_len:
            raise ShapeError(f"preference over {modality!r} has {c.shape[0]} rows, fewer than "
                             f"policy_len={policy_len} of {name}")
    prior = options.get("policy_prior")
    if prior is not None:
        prior = probability_table(prior, (num_policies,), f"{name} policy prior E", f"{num_policies} policies")
    return PolicyPlanner(name, states, controls, transitions, likelihoods, preferences,
                         policy_len=int(policy_len), gamma=float(gamma), policy_prior=prior,
                         use_utility=bool(options.get("use_utility", True)),
                         use_states_info_gain=bool(options.get("use_states_info_gain", True)), level=level)
