"""The full agreement sweep with pymdp 1.0: random structures, not just the test's six.

For each of --models random models (1 to 3 state factors, 1 to 3 modalities, sparse
dependencies, policy_len 1 to 3, at most 1,000 policies; a new structure per model, so JAX
compiles for each), run --steps agent steps with pymdp (jitted, float64) and with the facade on
the general path and on the fused plan, and print one JSON line per model with the largest
absolute differences of the state posteriors, q_pi and neg_efe, then a summary line.

    python examples/pymdp_sweep.py --models 60 --seed 0
"""
from __future__ import annotations

import argparse
import json
import time

import numpy as np

from fg_engine.interop import reference
from fg_engine.interop.pymdp import from_arrays
from fg_engine.lowering import Lowerings
from fg_engine.interop.random_models import random_pomdp, random_structure


def differences(agent, theirs: list[dict], observations) -> dict:
    worst = dict(qs=0.0, q_pi=0.0, neg_efe=0.0, actions_differ=0)
    for obs, ref in zip(observations, theirs):
        qs = agent.infer_states(obs)
        q_pi, neg_efe = agent.infer_policies()
        action = agent.sample_action()
        agent.update_empirical_prior(ref["action"])  # follow pymdp's action so the runs stay comparable
        worst["qs"] = max(worst["qs"], max(float(np.abs(a - b).max()) for a, b in zip(qs, ref["qs"])))
        worst["q_pi"] = max(worst["q_pi"], float(np.abs(q_pi - ref["q_pi"]).max()))
        worst["neg_efe"] = max(worst["neg_efe"], float(np.abs(neg_efe - ref["neg_efe"]).max()))
        worst["actions_differ"] += int(not np.array_equal(action, ref["action"]))
    return worst


def main() -> None:
    parser = argparse.ArgumentParser(description="fg_engine vs pymdp 1.0 on random models")
    parser.add_argument("--models", type=int, default=60)
    parser.add_argument("--steps", type=int, default=3)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--tol", type=float, default=1e-5)
    args = parser.parse_args()
    rng = np.random.default_rng(args.seed)
    overall = dict(qs=0.0, q_pi=0.0, neg_efe=0.0)
    failures, start = 0, time.perf_counter()
    for index in range(args.models):
        structure = random_structure(rng)
        model = random_pomdp(rng, structure, steps=args.steps, concentration=float(rng.choice([0.5, 1.0, 4.0])))
        theirs = reference.run(model)
        row = dict(index=index, num_states=structure.num_states, num_obs=structure.num_obs,
                   num_controls=structure.num_controls, A_dependencies=structure.A_dependencies,
                   B_dependencies=structure.B_dependencies, policy_len=structure.policy_len,
                   num_policies=structure.num_policies)
        for name, agent in (("general", from_arrays(**model.arrays(), lowerings=Lowerings())),
                            ("fused", from_arrays(**model.arrays()))):
            worst = differences(agent, theirs, model.observations)
            row[name] = worst
            for key in overall:
                overall[key] = max(overall[key], worst[key])
            failures += int(max(worst["qs"], worst["q_pi"], worst["neg_efe"]) > args.tol)
        print(json.dumps(row), flush=True)
    print(json.dumps(dict(summary=True, models=args.models, steps=args.steps, max_abs_difference=overall,
                          over_tolerance=failures, tol=args.tol, seconds=round(time.perf_counter() - start, 1))))


if __name__ == "__main__":
    main()
