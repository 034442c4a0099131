"""A privileged scripted oracle: it solves every stage by teleports, through the environment's step.

Per stage it teleports the base to a collision-free floor cell near the stage's target (facing
it), then: Pick teleports the object into the hand and closes the gripper (the magic grasp takes
it); Place opens the gripper and teleports the object upright onto its goal; Open / Close set the
drawer or door joint (objects inside a drawer ride along), or, with physical=True, pull the handle
through the magic grasp along a scripted gripper path (tasks.handle_script). Each is followed
by env.step calls, so the stages, predicates, rewards and termination are exactly the
environment's. It proves the task machinery, not any skill. As an agent of the benchmark runner
(`--agent oracle`) it runs through tasks.bench.oracle_agent, which passes the runner's env.step as
`step`.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from models.quaternion import from_yaw
from robots.action import make_action
from tasks.env import TaskEnv
from tasks.handle_script import HandleScript, HandleScriptError
from tasks.stages import Close, Open, Pick, Place

STAND_RADII = (0.8, 1.2, 1.6)      # m: base cells are searched within these distances of a target, in turn
MIN_STAND = 0.45                   # m: and no closer than this
SETTLE = 6                         # env steps given to a stage's predicate to register
DRAWER_OPEN, DOOR_OPEN = 0.45, 1.9  # joint positions the oracle opens to (>= 0.4 m, >= 1.42 rad)
PULL = {"drawer": (0.47, 0.15), "door": (1.55, 0.4)}   # physical: open to q at rate (m/s, rad/s)


@dataclass(frozen=True)
class OracleResult:
    """One episode: success, per-stage flags (in order), steps used, return."""

    success: bool
    stages: dict[str, bool]
    steps: int
    episode_return: float


class ScriptedOracle:
    """Drives `env` (a TaskEnv, unwrapped) through its current stage until the episode ends.

    step(action) -> (obs, reward, terminated, truncated, info) applies one action (default env.step).
    records: one dict per stage tried (skill, attempts, success, steps), the runner's skill records.
    """

    def __init__(self, env: TaskEnv, physical: bool = False, step=None) -> None:
        self.env, self.physical = env, physical
        self._apply = env.step if step is None else step
        self.script_errors: list[str] = []
        self.records: list[dict] = []

    def run(self, seed: int | None = None, index: int | None = None) -> OracleResult:
        options = None if index is None else {"index": index}
        _, info = self.env.reset(seed=seed, options=options)
        return self.solve(info)

    def solve(self, info: dict) -> OracleResult:
        """Solve the episode the env was just reset to (`info`: the reset's info)."""
        self.total, self.done, self._info = 0.0, False, info
        self._let_go: dict[str, tuple] = {}
        while not self.done:
            stage = self.env.current_stage
            if stage is None:                 # all stages reached but the goals do not hold: give up
                break
            before, steps = self.env.tracker.completed, self.env.steps
            info = self._solve(stage)
            self.records.append({"skill": type(stage).__name__, "attempts": 1,
                                 "success": self.env.tracker.completed > before, "steps": self.env.steps - steps})
            if not self.done and self.env.tracker.completed == before:
                break                          # the stage did not register: the oracle failed
        return OracleResult(bool(info["success"]), dict(info["stages"]), self.env.steps, self.total)

    # --- stepping ------------------------------------------------------------------------------
    def _step(self, gripper: float = 0.0) -> dict:
        return self._act(make_action(gripper=gripper))

    def _act(self, action) -> dict:
        if self.done:                        # the episode ended mid-script: do not step past it
            return self._info
        _, reward, terminated, truncated, info = self._apply(action)
        self.total += reward
        self.done = terminated or truncated
        self._info = info
        return info

    def _settle(self, before: int) -> dict:
        info = self._info
        for _ in range(SETTLE):
            if self.done or self.env.tracker.completed > before:
                break
            info = self._step()
        return info

    def _solve(self, stage) -> dict:
        before = self.env.tracker.completed
        if isinstance(stage, Pick):
            self._pick(stage)
        elif isinstance(stage, Place):
            self._place(stage)
        elif isinstance(stage, (Open, Close)) and self.physical:
            self._pull(stage)
        elif isinstance(stage, (Open, Close)):
            self._articulate(stage)
        return self._settle(before)

    # --- the stages ----------------------------------------------------------------------------
    def _pick(self, stage: Pick) -> None:
        control, world = self.env.control, self.env.world
        pos, quat = world.position(stage.object), self.env.data.xquat[self.env.model.body(stage.object).id].copy()

        def clear_in_hand() -> bool:
            control.teleport_object(stage.object, self.env.robot.observe()["ee_pos"])
            clear = not control.collisions((stage.object,))
            if not clear:
                control.teleport_object(stage.object, pos, quat)
            return clear

        if not self._stand_near(pos, clear_in_hand):
            control.teleport_object(stage.object, self.env.robot.observe()["ee_pos"])
        self._step(gripper=1.0)

    def _place(self, stage: Place) -> None:
        goal, control = np.array(stage.goal), self.env.control
        self._stand_near(goal)
        self._step(gripper=-1.0)
        yaw = self.env.episode.object(stage.object).yaw
        control.teleport_object(stage.object, goal, from_yaw(yaw))
        if control.collisions((stage.object,)):       # the arm is in the way: step back
            self._stand_near(goal, lambda: not control.collisions((stage.object,)))
        self._step()

    def _articulate(self, stage: Open | Close) -> None:
        art, control = stage.articulation, self.env.control
        q_now = self.env.world.joint(art.joint)
        q = 0.0 if isinstance(stage, Close) else (DRAWER_OPEN if art.kind == "drawer" else DOOR_OPEN)

        def clear_at_target() -> bool:
            control.set_articulation(art, q)
            clear = not control.robot_collisions()
            if not clear:
                control.set_articulation(art, q_now)
            return clear

        if not self._stand_near(self.env.world.handle_at(art.body, q), clear_at_target):
            control.set_articulation(art, q)
        self._step()

    def _pull(self, stage: Open | Close) -> None:
        """Open or close by the handle; a close starts where the robot let go after opening
        (privileged teleport back to that base pose and arm configuration), else from a fresh stand."""
        art = stage.articulation
        q_open, rate = PULL[art.kind]
        script = HandleScript(self.env, art, step=self._act)
        try:
            let_go = self._let_go.pop(art.body, None)
            if let_go is None or not self._restore(*let_go):
                script.stand()
            script.grasp()
            script.move_joint(0.0 if isinstance(stage, Close) else q_open, rate)
            observed = self.env.robot.observe()
            self._let_go[art.body] = (observed["base_pose"], observed["joint"])
            script.release()
        except HandleScriptError as error:
            self.script_errors.append(f"{stage.name}: {error}")

    def _restore(self, base_pose, arm) -> bool:
        self.env.robot.set_arm(arm)
        return self.env.control.place_base(*base_pose)

    # --- base placement ------------------------------------------------------------------------
    def _stand_near(self, point, accept=None) -> bool:
        """Teleport the base to the nearest collision-free main-region cell at MIN_STAND .. r of
        `point` (3,), facing it, for which accept() (if given) also holds. False when none was found
        (the base then stays where it was)."""
        info, control = self.env.privileged, self.env.control
        grid = info.floor_grid()
        cells = np.argwhere(info.traversable())
        xy = grid.to_world(cells)
        distance = np.linalg.norm(xy - np.asarray(point)[:2], axis=1)
        start = self.env.robot.observe()["base_pose"]
        for radius in STAND_RADII:
            for k in np.argsort(distance):
                if distance[k] < MIN_STAND:
                    continue
                if distance[k] > radius:
                    break
                yaw = float(np.arctan2(point[1] - xy[k, 1], point[0] - xy[k, 0]))
                if control.place_base(xy[k, 0], xy[k, 1], yaw) and (accept is None or accept()):
                    return True
        control.place_base(*start)
        return False
