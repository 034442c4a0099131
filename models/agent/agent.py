"""The agent: `reset(obs, info)` declares the episode's generative model, `step(obs)` is one tick.

    agent = ActiveInferenceAgent(chain, geometry)       # a robot's arm chain and base geometry
    agent.reset(obs, info)                               # info["facts"]: models.agent.facts.TaskFacts
    action = agent.step(obs)                             # (10,) [V, omega, 7 arm velocities, gripper]

One tick: the observation dict enters the graph only through its observation ports (the
controller's sensors, the navigation level's base pose, the obstacle feed), the one `Scheduler`
runs every level that is due (the controller every tick, the discrete levels on their events), and
the action is read from the controller's action variables. Nothing else updates a level.
"""
from __future__ import annotations

import numpy as np

from fg_engine import Scheduler
from models.agent.hierarchy import AgentConfig, AgentLevels, build_agent_graph
from models.binding import ActionReader, ObservationBinding, ObstacleFeed, SensorPort, holding_index
from models.haif.whole_body import BaseGeometry
from models.kinematics import KinematicChain
from models.obstacles import NO_OBSTACLES, ObstacleSource, StaticObstacles
from models.task.structure import skill_kind


class AgentError(RuntimeError):
    """The agent was stepped before reset, or reset without the facts it needs."""


#: a task-level report's observation that means its skill succeeded, per skill kind
_SUCCESS = {"move": lambda o: o != "elsewhere", "pick": lambda o: o in ("held", "holding"),
            "place": lambda o: o in ("at_goal", "empty"), "open": lambda o: o == "open",
            "close": lambda o: o == "closed", "wait": lambda o: True}


def _hand_outcome(is_holding) -> str:
    """The holding flag as the task level's hand outcome (read whenever the task level runs)."""
    return "holding" if holding_index(is_holding) else "empty"


def skill_outcome(event) -> tuple[str, bool] | None:
    """(skill, success) of a skill's report to the task level (source "skill:<name>"), else None."""
    source = str(event.source or "")
    if not source.startswith("skill:"):
        return None
    skill = source[len("skill:"):]
    return skill, bool(_SUCCESS[skill_kind(skill)](str(event.observation)))


class ActiveInferenceAgent:
    """obstacles: what fills the controller's obstacle port every tick (none by default);
    perception: a models.agent.perception.MapPerception (the `map` level: its obstacles fill the
    port, its floor grid routes navigation) or None (privileged floor grid);
    controller: models.haif.whole_body.declare_whole_body's keyword parameters."""

    name = "aif"

    def __init__(self, chain: KinematicChain, geometry: BaseGeometry, config: AgentConfig = AgentConfig(),
                 obstacles: ObstacleSource | None = None, perception=None, **controller) -> None:
        self.chain, self.geometry, self.settings = chain, geometry, config
        self.perception, self.map = perception, None
        # no obstacles by default: with one in range the controller leaves its fused plan (~7 ms a tick)
        self.obstacles = obstacles or StaticObstacles(NO_OBSTACLES)
        self.controller_params = controller
        self.levels: AgentLevels | None = None
        self.scheduler: Scheduler | None = None

    # --- the two calls of the agent protocol ---------------------------------------------------
    def reset(self, obs: dict, info: dict) -> None:
        if "facts" not in info:
            raise AgentError("reset needs info['facts'] (models.agent.facts.TaskFacts), as tasks' environments give")
        self.levels = build_agent_graph(info["facts"], self.chain, self.geometry, self.settings,
                                        **self.controller_params)
        graph, controller = self.levels.graph, self.levels.controller
        # the map level (models.agent.perception), declared before the scheduler plans the graph
        self.map = self.perception.declare(self.levels) if self.perception is not None else None
        obstacles = self.map.obstacles if self.map is not None else self.obstacles
        # free energy is computed on demand (telemetry), not recorded every tick: it costs a third of a tick
        self.scheduler = Scheduler(graph, record_free_energy=False)
        task = self.levels.task
        sensors = controller.sensors() + [SensorPort("base_pose", self.levels.navigation.pose_port),
                                          SensorPort("is_holding", task.ports["hand"], convert=_hand_outcome),
                                          SensorPort(("obj_start", "obj_goal"), self.levels.sighting_port,
                                                     convert=np.concatenate),
                                          ObstacleFeed(obstacles, controller.ports.obstacles)]
        self.binding = ObservationBinding(graph, sensors)
        self.reader = ActionReader(graph, controller.actions, self.geometry.wheel_radius, self.geometry.wheel_separation)
        controller.reset(obs)
        self.steps = 0
        self._history: list[tuple[str, int]] = []        # (skill, step it was chosen)
        self._outcomes: list[tuple[str, bool, int]] = []  # (skill, success, step)

    def step(self, obs: dict) -> np.ndarray:
        if self.scheduler is None:
            raise AgentError("call reset(obs, info) before step(obs)")
        if self.scheduler.step_count == 0:
            self.scheduler.plan()                   # before the feeds: what they call compiles in the plan's batch
        if self.map is not None:
            self.map.feed(obs)
        self.binding.feed(obs)
        events = self.scheduler.step()
        self.steps += 1
        self._note(events)
        return self.reader.read()

    # --- what the benchmark and the recorder read ----------------------------------------------
    def _note(self, events) -> None:
        """Record skill choices (the task level's command events) and outcomes (its reports)."""
        for event in events:
            if event.modality == self.levels.skills.command_port:
                self._history.append((str(event.observation), self.steps))
            outcome = skill_outcome(event)
            if outcome is not None and (not self._outcomes or self._outcomes[-1][::2] != (outcome[0], self.steps)):
                self._outcomes.append((*outcome, self.steps))      # one record per report (a pick sends two events)

    def skill_records(self) -> list[dict]:
        """One record per skill the task level chose (e.g. pick_0), in first-chosen order:
        attempts (times chosen), success (its last outcome), steps (spent in it)."""
        records: dict[str, dict] = {}
        chosen = self._history + [("end", self.steps)]
        for (skill, start), (_, end) in zip(chosen, chosen[1:]):
            record = records.setdefault(skill, {"skill": skill, "attempts": 0, "success": False, "steps": 0})
            record["attempts"] += 1
            record["steps"] += end - start
        for skill, success, _ in self._outcomes:
            if skill in records:
                records[skill]["success"] = success
        return [r for name, r in records.items() if skill_kind(name) != "wait"]

    def config(self) -> dict:
        """The agent's configuration (provenance of benchmark rows)."""
        perception = {"map": "privileged"} if self.perception is None else self.perception.settings.as_dict()
        return {"agent": "aif", **self.settings.as_dict(), **perception}

    def env_options(self) -> dict:
        """Environment options the agent needs (the map's cameras), for the episode runner."""
        return {} if self.perception is None else self.perception.env_options()

    def telemetry(self) -> dict:
        """What a recording shows: the active skill and step, goals, the route, free energy per level."""
        levels = self.levels
        goal = levels.controller.goal.goal
        route = levels.navigation.route
        free_energy = {name: levels.graph.free_energy(name) for name in levels.graph.levels}
        return {"skill": f"{levels.task.chosen()} / {levels.skills.active()}",
                "goal_ee": goal.ee_position, "goal_base": goal.base_position,
                "plan_path": getattr(route, "waypoints", None), "free_energy": free_energy,
                "graph": levels.graph, **({} if self.map is None else {"map": self.map.telemetry()})}
