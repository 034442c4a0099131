"""Discrete agent cycle (infer_states + infer_policies + sample_action): fg_engine vs pymdp 1.0.

One JSON line per model size, all measured in this run on this machine:
  ours_ms           the pymdp facade on the graph, general scheduler path (per-factor messages)
  ours_compiled_ms  the same graph with its level schedule compiled into a fused plan
  pymdp_jit_ms      pymdp's three calls inside one equinox.filter_jit function (after warm-up)
  pymdp_eager_ms    pymdp's three calls without jit (as a user calls them)
Medians over repetitions; float64 everywhere. Run: python examples/benchmarks/discrete_vs_pymdp.py
"""
from __future__ import annotations

import argparse
import json
import time

import numpy as np

SIZES = [
    dict(num_states=[4, 3], num_obs=[5, 4], num_controls=[4, 2], policy_len=2),
    dict(num_states=[10, 8, 6], num_obs=[12, 10, 8], num_controls=[3, 3, 1], policy_len=2),
    dict(num_states=[20], num_obs=[20], num_controls=[5], policy_len=4),
]


def model_for(size: dict, seed: int = 0):
    from fg_engine.interop.random_models import Structure, random_pomdp

    nf, nm = len(size["num_states"]), len(size["num_obs"])
    structure = Structure(tuple(size["num_states"]), tuple(size["num_obs"]), tuple(size["num_controls"]),
                          tuple(tuple(range(nf)) for _ in range(nm)), tuple((f,) for f in range(nf)),
                          size["policy_len"])
    return random_pomdp(np.random.default_rng(seed), structure, steps=1)


def median_ms(fn, repeats: int, budget_s: float = 5.0) -> float:
    times = []
    start = time.perf_counter()
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
        if time.perf_counter() - start > budget_s and len(times) >= 3:
            break
    return 1e3 * float(np.median(times))


def ours(model, compiled: bool):
    from fg_engine.interop.pymdp import from_arrays

    agent = from_arrays(**model.arrays())
    if compiled:
        agent.compile()
    obs = model.observations[0]

    def cycle():
        agent.infer_states(obs)
        agent.infer_policies()
        agent.sample_action()
    return cycle, agent


def pymdp_cycles(model):
    import jax

    from fg_engine.interop import reference

    agent = reference.make_agent(model)
    obs = reference.observation(model.observations[0])

    def three(agent, obs):
        qs = agent.infer_states(obs, agent.D)
        q_pi, neg_efe = agent.infer_policies(qs)
        return agent.sample_action(q_pi), q_pi

    import equinox as eqx
    jitted = eqx.filter_jit(three)
    jax.block_until_ready(jitted(agent, obs))
    return (lambda: jax.block_until_ready(jitted(agent, obs))), (lambda: jax.block_until_ready(three(agent, obs))), jitted, agent, obs


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=2000)
    parser.add_argument("--eager-repeats", type=int, default=5)
    args = parser.parse_args()
    for size in SIZES:
        model = model_for(size)
        general, agent = ours(model, compiled=False)
        fused, fused_agent = ours(model, compiled=True)
        jit_cycle, eager_cycle, jitted, pagent, pobs = pymdp_cycles(model)
        general(); fused()
        _, q_pi_theirs = jitted(pagent, pobs)
        agree = max(float(np.abs(agent.planner.q_pi - np.asarray(q_pi_theirs)[0]).max()),
                    float(np.abs(fused_agent.planner.q_pi - np.asarray(q_pi_theirs)[0]).max()))
        row = dict(size, num_policies=int(agent.planner.num_policies),
                   ours_ms=round(median_ms(general, args.repeats), 4),
                   ours_compiled_ms=round(median_ms(fused, args.repeats), 4),
                   pymdp_jit_ms=round(median_ms(jit_cycle, args.repeats), 4),
                   pymdp_eager_ms=round(median_ms(eager_cycle, args.eager_repeats, budget_s=30.0), 2),
                   max_abs_q_pi_difference=agree)
        row["compiled_speedup_vs_jit"] = round(row["pymdp_jit_ms"] / row["ours_compiled_ms"], 2)
        row["compiled_speedup_vs_eager"] = round(row["pymdp_eager_ms"] / row["ours_compiled_ms"], 1)
        print(json.dumps(row), flush=True)


if __name__ == "__main__":
    main()
