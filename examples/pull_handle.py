"""The Fetch opens and closes a drawer and the fridge door of a SetTable episode by pulling the handle
through the magic grasp along a scripted gripper path; prints one JSON line per articulation with the
joint positions reached and what the predicates say.

    python examples/pull_handle.py [--split val] [--index 3]
"""
from __future__ import annotations

import argparse
import json

from tasks import predicates
from tasks.env import SetTableEnv
from tasks.handle_script import HandleScript
from tasks.oracle import PULL


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--split", default="val")
    parser.add_argument("--index", type=int, default=3)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    env = SetTableEnv(split=args.split, index=args.index)
    for stage_index in (0, 4):                      # open_drawer's drawer, open_fridge's door
        env.reset(seed=args.seed)
        art = env.episode.stages[stage_index].articulation
        script = HandleScript(env, art)
        script.stand()
        q_start = script.q
        reach_steps = script.grasp()
        q_open, rate = PULL[art.kind]
        opened = script.move_joint(q_open, rate)[-1]
        held_open = env.robot.held == art.body
        open_ok = predicates.is_open(opened, art) and not predicates.is_closed(opened, art)
        closed = script.move_joint(0.0, rate)[-1]
        closed_ok = predicates.is_closed(closed, art) and not predicates.is_open(closed, art)
        held_closed = env.robot.held == art.body
        script.release()
        print(json.dumps({"episode": [args.split, args.index], "articulation": art.body, "kind": art.kind,
                          "q_start": round(q_start, 4), "reach_steps": reach_steps, "q_opened": round(opened, 4),
                          "open_predicate": open_ok, "q_closed": round(closed, 4), "closed_predicate": closed_ok,
                          "handle_held_when_open_and_closed": held_open and held_closed}))
    env.close()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
