"""Discrete agent cycle (infer_states + infer_policies + sample_action): fg_engine vs pymdp 1.0.

Both sides at their best, measured in this run on this machine, float64 everywhere:
  ours_ms               the pymdp facade as a user builds it (`from_arrays`, no compile call: the
                        level runs its fused plan by default), deterministic selection
  ours_sampled_ms       the same, the policy drawn from q(pi) (`sample_action(rng)`)
  pymdp_jit_ms          pymdp's three calls in one pure function of (agent, observation, key)
                        under plain `jax.jit`, after warm-up, `block_until_ready`, deterministic
  pymdp_jit_sampled_ms  the same with action_selection="stochastic" (one key per batch row)
  ours_first_call_s     the first cycle of a fresh facade in this process (numba kernels loaded
                        from the on-disk cache, or compiled if the cache is empty)
Medians over about 16 s per size, the four timed in turns of a tenth of a second, the turns'
order rotated each round, after an untimed round.
Then two lines for the first cycle in a fresh process (the size
[10,8,6], numba's on-disk cache in a new temporary folder: emptied, then warm), wall and CPU
seconds (CPU time tells what the compilation costs on a core of its own on a shared machine).
Run: python examples/benchmarks/discrete_vs_pymdp.py
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import time

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from fresh_process import first_runs  # noqa: E402  (a sibling script)

SIZES = [
    dict(num_states=[4, 3], num_obs=[5, 4], num_controls=[4, 2], policy_len=2),
    dict(num_states=[10, 8, 6], num_obs=[12, 10, 8], num_controls=[3, 3, 1], policy_len=2),
    dict(num_states=[20], num_obs=[20], num_controls=[5], policy_len=4),
    dict(num_states=[6, 6], num_obs=[7, 7], num_controls=[6, 6], policy_len=3),
]


def model_for(size: dict, seed: int = 0):
    from fg_engine.interop.random_models import Structure, random_pomdp

    nf, nm = len(size["num_states"]), len(size["num_obs"])
    structure = Structure(tuple(size["num_states"]), tuple(size["num_obs"]), tuple(size["num_controls"]),
                          tuple(tuple(range(nf)) for _ in range(nm)), tuple((f,) for f in range(nf)),
                          size["policy_len"])
    return random_pomdp(np.random.default_rng(seed), structure, steps=1)


def medians_ms(fns: dict, budget_s: float = 16.0, turn_s: float = 0.1) -> dict:
    """Median ms per call of each callable in `fns`, timed in turns of about `turn_s` seconds each,
    the order of the turns rotated every round, for about `budget_s` seconds in all: a shared
    machine runs a process at half speed for stretches of a tenth of a second to seconds, and
    timed one after the other (or in long turns) a side could get a slow stretch the other did
    not. One untimed round first: right after pymdp's tracing and compiling, a cycle runs up to
    twice as long for about a tenth of a second (measured), which fell on whichever side was
    timed first. Every side gets every round's turn (a cap on calls
    would time a fast side in its first turn alone)."""
    names, times = list(fns), {name: [] for name in fns}

    def turn(name: str, samples: list | None) -> None:
        fn, turn_start = fns[name], time.perf_counter()
        while time.perf_counter() - turn_start < turn_s:
            t0 = time.perf_counter()
            fn()
            if samples is not None:
                samples.append(time.perf_counter() - t0)

    for name in names:
        turn(name, None)
    start, round_ = time.perf_counter(), 0
    while round_ < 2 or time.perf_counter() - start < budget_s:
        for name in names[round_ % len(names):] + names[:round_ % len(names)]:
            turn(name, times[name])
        round_ += 1
    return {name: 1e3 * float(np.median(samples)) for name, samples in times.items()}


def ours(model, seed: int = 0):
    """(deterministic cycle, sampled cycle, first-cycle seconds, the facade)."""
    from fg_engine.interop.pymdp import from_arrays

    agent = from_arrays(**model.arrays())
    obs, rng = model.observations[0], np.random.default_rng(seed)

    def cycle():
        agent.infer_states(obs)
        agent.infer_policies()
        return agent.sample_action()

    def sampled():
        agent.infer_states(obs)
        agent.infer_policies()
        return agent.sample_action(rng)

    t0 = time.perf_counter()
    cycle()
    return cycle, sampled, time.perf_counter() - t0, agent


def pymdp_cycles(model, seed: int = 0):
    """(deterministic cycle, sampled cycle, q_pi of the deterministic agent), each jitted and warm."""
    import jax
    import jax.random as jr

    from fg_engine.interop import reference

    obs = reference.observation(model.observations[0])

    def cycle(agent, obs, key):
        qs = agent.infer_states(obs, agent.D)
        q_pi, _ = agent.infer_policies(qs)
        keys = jr.split(key, agent.batch_size)          # one key per batch row
        return agent.sample_action(q_pi, rng_key=keys), q_pi

    jitted = jax.jit(cycle)
    runs = []
    for selection in ("deterministic", "stochastic"):
        agent = reference.make_agent(model, action_selection=selection)
        key = jr.PRNGKey(seed)
        jax.block_until_ready(jitted(agent, obs, key))          # warm-up: trace and compile

        def run(agent=agent, state={"key": key}):
            state["key"], sub = jr.split(state["key"])
            return jax.block_until_ready(jitted(agent, obs, sub))
        run()
        runs.append((run, agent))
    q_pi = np.asarray(jitted(runs[0][1], obs, jr.PRNGKey(seed))[1])[0]
    return runs[0][0], runs[1][0], q_pi


FIRST_CYCLE = """
import json, sys, time
import numpy as np
sys.path.insert(0, {here!r})
from discrete_vs_pymdp import SIZES, model_for
from fg_engine.interop.pymdp import from_arrays
model = model_for(SIZES[{index}])
agent = from_arrays(**model.arrays())
wall, cpu = time.perf_counter(), time.process_time()
agent.infer_states(model.observations[0]); agent.infer_policies(); agent.sample_action(np.random.default_rng(0))
print(json.dumps(dict(wall=time.perf_counter() - wall, cpu=time.process_time() - cpu)))
"""


def first_cycles(index: int = 1) -> list[dict]:
    """The first cycle of a fresh process on an emptied numba cache, then on the warm one."""
    code = FIRST_CYCLE.format(here=os.path.dirname(os.path.abspath(__file__)), index=index)
    return [dict(first_cycle=SIZES[index], numba_cache=run["numba_cache"], ours_first_call_s=run["wall_s"],
                 ours_first_call_cpu_s=run["cpu_s"]) for run in first_runs(code)]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--budget", type=float, default=16.0, help="seconds of timing per size")
    parser.add_argument("--sizes", type=int, nargs="*", default=list(range(len(SIZES))), help="indices into SIZES")
    args = parser.parse_args()
    for index in args.sizes:
        size = SIZES[index]
        model = model_for(size)
        cycle, sampled, first_s, agent = ours(model)
        theirs, theirs_sampled, q_pi = pymdp_cycles(model)
        medians = medians_ms(dict(ours_ms=cycle, ours_sampled_ms=sampled, pymdp_jit_ms=theirs,
                                  pymdp_jit_sampled_ms=theirs_sampled), args.budget)
        row = dict(size, policies=int(agent.planner.num_policies),
                   **{name: round(value, 4) for name, value in medians.items()},
                   ours_first_call_s=round(first_s, 3),
                   max_abs_q_pi_difference=float(np.abs(agent.planner.q_pi - q_pi).max()))
        row["ours_over_pymdp"] = round(row["ours_ms"] / row["pymdp_jit_ms"], 3)
        row["ours_over_pymdp_sampled"] = round(row["ours_sampled_ms"] / row["pymdp_jit_sampled_ms"], 3)
        print(json.dumps(row), flush=True)
    for row in first_cycles():
        print(json.dumps(row), flush=True)


if __name__ == "__main__":
    main()
