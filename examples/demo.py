"""The project's main demo, on a small default.

    python examples/demo.py [--out aif_demo] [--episodes 2] [--agent-steps 900] [--seed 0]

1. Two discrete levels on one factor graph (examples/two_level.py): the upper level's action
   posterior becomes the lower level's prior, the lower level's events tick the upper one. Its graph
   is written as .png, .dot and .rrd.
2. The whole-body HAIF controller on the simulated Fetch, declared into a graph
   (models.haif.whole_body.declare_whole_body) and ticked by that graph's scheduler, the robot
   feeding its observation ports and reading its action variables (robots.graph_binding.RobotInGraph):
   an end-effector target at table height, 1.5 m beyond the arm's stationary reach, written as
   the controller's goal set, is reached by driving, turning and reaching at once, and the level
   reports "goal reached". A top-down picture of the base and end-effector paths is written.
3. A few benchmark episodes of each task (val split) run by the privileged scripted oracle
   (tasks.oracle: it teleports objects, but the Fetch opens and closes drawers and the fridge by
   pulling their handles), with the benchmark's stage-wise metrics, and a map of each episode.
4. The hierarchical active-inference agent (robots.fetch_agent: task POMDP, pick & place retry
   model, skills, A* navigation and the whole-body controller in one graph, one scheduler tick
   per control step) on the first val episode of each task, for --agent-steps control steps, judged
   by the benchmark's stage metrics; the SetTable run is recorded for rerun (agent_SetTable.rrd).

Every result is printed as one JSON line; the files go to --out.
"""
from __future__ import annotations

import argparse
import importlib.util
import json
import time
from pathlib import Path

import robots  # noqa: F401  (chooses the GL backend before mujoco is imported)
import mujoco
import numpy as np

EXAMPLES = Path(__file__).resolve().parent
TABLE_HEIGHT = 0.75          # m
BEYOND_REACH = 1.5           # m past the arm's stationary reach
ARM_REACH = 1.17             # m, shoulder to end-effector point, the Fetch arm stretched out


def _two_level_module():
    spec = importlib.util.spec_from_file_location("two_level", EXAMPLES / "two_level.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def two_level(out: Path, seed: int) -> dict:
    from fg_engine.export import export

    result = _two_level_module().run(seed=seed)
    files = [export(result["graph"], str(out / f"two_level{suffix}")) for suffix in (".png", ".dot", ".rrd")]
    events = [event for entry in result["log"] for event in entry["events"]]
    return {"part": "two_level", "steps": len(result["log"]), "events": events,
            "item_belief": result["log"][-1]["item"], "final_cell": result["log"][-1]["cell"],
            "free_energy_ticks": {level: len(result["scheduler"].free_energy_trace(level))
                                  for level in ("errand", "walk")},
            "files": files}


def _open_floor():
    from robots.fetch import ARM_REST, add_fetch
    from robots.robot import FetchRobot

    spec = mujoco.MjSpec()
    spec.worldbody.add_geom(name="floor", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[20, 20, 0.1])
    add_fetch(spec)
    model = spec.compile()
    robot = FetchRobot(model, mujoco.MjData(model))
    robot.set_arm(ARM_REST)
    return robot


def whole_body(out: Path, max_steps: int = 600) -> dict:
    from fg_engine import Graph, Scheduler
    from models.goals import GoalSet
    from models.haif.whole_body import declare_whole_body
    from robots.graph_binding import RobotInGraph
    from robots.haif import base_geometry

    robot = _open_floor()
    graph = Graph("demo")
    handles = declare_whole_body(graph, "whole_body", "wb", robot.arm_chain(), base_geometry(robot))
    loop = RobotInGraph(robot, Scheduler(graph, record_free_energy=False), handles.sensors(), handles.actions)
    handles.reset(robot.observe())
    shoulder = robot.data.xpos[robot.model.body("shoulder_pan_link").id]
    target = np.array([shoulder[0] + ARM_REACH + BEYOND_REACH, shoulder[1] - 0.5, TABLE_HEIGHT])
    handles.write_goal(GoalSet(ee_position=target))
    base_path, ee_path, reached_event = [], [], None
    for step in range(1, max_steps + 1):
        tick = loop.tick()
        if reached_event is None and any(e.modality == handles.events.goal_reached for e in tick.events):
            reached_event = step
        obs = robot.observe()
        base_path.append(obs["base_pose"][:2].copy())
        ee_path.append(obs["ee_pos"].copy())
        error = float(np.linalg.norm(obs["ee_pos"] - target))
        if error < 0.02 and reached_event is not None:
            break
    picture = _draw_paths(out / "whole_body.png", np.array(base_path), np.array(ee_path), target)
    x, y, yaw = robot.observe()["base_pose"]
    robot.close()
    return {"part": "whole_body", "target": target.round(3).tolist(), "reached": error < 0.02,
            "steps": step, "goal_reached_event_step": reached_event, "ee_error_m": round(error, 4), "base_travel_m": round(float(np.hypot(x, y)), 3),
            "base_yaw_rad": round(float(yaw), 3), "files": [picture]}


def _draw_paths(path: Path, base: np.ndarray, ee: np.ndarray, target: np.ndarray) -> str:
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(6, 4))
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    ax.plot(base[:, 0], base[:, 1], label="base")
    ax.plot(ee[:, 0], ee[:, 1], label="end-effector")
    ax.plot(*target[:2], "r*", markersize=14, label="target")
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(f"whole-body reach, {len(base)} control steps at 30 Hz")
    ax.legend(loc="lower left")
    fig.savefig(path, dpi=110, bbox_inches="tight")
    return str(path)


def benchmark_episodes(out: Path, episodes: int, seed: int) -> list[dict]:
    import gymnasium as gym

    import tasks
    from tasks.episode_generation import robot_start
    from tasks.metrics import stage_success_rates
    from tasks.oracle import ScriptedOracle
    from tasks.render_map import draw_episode

    lines = []
    for task, env_id in tasks.ENV_IDS.items():
        env = gym.make(env_id, split="val", index=0).unwrapped
        oracle = ScriptedOracle(env, physical=True)
        flags, successes, started = [], [], time.perf_counter()
        for index in range(episodes):
            result = oracle.run(seed=seed + index, index=index)
            flags.append(list(result.stages.values()))
            successes.append(result.success)
        picture = draw_episode(env.episode, robot_start(env.episode, seed + episodes - 1), out / f"{task}_map.png")
        env.close()
        lines.append({"part": "oracle_episodes", "task": task, "split": "val", "episodes": episodes,
                      "success_rate": float(np.mean(successes)),
                      "stage_success": dict(zip(result.stages, map(float, stage_success_rates(flags)))),
                      "seconds": round(time.perf_counter() - started, 1), "files": [str(picture)]})
    return lines


def agent_episodes(out: Path, max_steps: int, seed: int) -> list[dict]:
    from robots.fetch_agent import make_agent
    from tasks import ENV_IDS
    from tasks.episode_runner import run_episode
    from tasks.recording import EpisodeRecorder

    lines = []
    for task in ENV_IDS:
        recorder = EpisodeRecorder(str(out / f"agent_{task}.rrd")) if task == "SetTable" else None
        try:
            row = run_episode(make_agent(), task, "val", 0, seed, max_steps=max_steps, observer=recorder)
        finally:
            if recorder is not None:
                recorder.close()
        lines.append({"part": "agent_episode", "task": task, "split": "val", "index": 0, "seed": seed,
                      "steps": row["steps"], "success": row["success"],
                      "stages_done": sum(row["stages"].values()), "stages": row["stages"],
                      "skills": [(r["skill"], r["attempts"], r["success"]) for r in row["skills"]],
                      "failure": row["failure"], "seconds": round(row["wall_s"], 1),
                      "files": [recorder.path] if recorder is not None else []})
    return lines


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="aif_demo", help="folder for the pictures and recordings")
    parser.add_argument("--episodes", type=int, default=2, help="oracle episodes per task")
    parser.add_argument("--agent-steps", type=int, default=900, help="control steps of each agent episode")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    if args.episodes < 1:
        parser.error("--episodes must be at least 1")
    if args.agent_steps < 1:
        parser.error("--agent-steps must be at least 1")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    print("[1/4] two discrete levels on one graph", flush=True)
    print(json.dumps(two_level(out, args.seed)), flush=True)
    print("[2/4] whole-body HAIF on the simulated Fetch", flush=True)
    print(json.dumps(whole_body(out)), flush=True)
    print(f"[3/4] {args.episodes} oracle episode(s) per task", flush=True)
    for line in benchmark_episodes(out, args.episodes, args.seed):
        print(json.dumps(line), flush=True)
    print(f"[4/4] the agent on one episode per task ({args.agent_steps} control steps each)", flush=True)
    for line in agent_episodes(out, args.agent_steps, args.seed):
        print(json.dumps(line), flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
