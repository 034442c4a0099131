"""The arm controller's events: goal reached after N ticks within the tolerance, re-armed by a
new goal even when it lies within the tolerance of the old one, and a timeout (never silence)
on a goal the arm cannot reach. Oracles: MuJoCo's own kinematics for the reached point, and a
scripted replay of the stall rule on the sensed errors for the timeout."""
from __future__ import annotations

import robots  # noqa: F401  (chooses the GL backend before mujoco is imported)
import mujoco
import numpy as np

from arms import compiled
from models.goals import GoalSet
from models.haif.arm import ArmParams
from models.haif.events import EventParams
from models.haif.standalone import standalone_arm
from robots.chain import extract_chain

TOLERANCE, TICKS = 0.02, 6


def offset_arm():
    model, data, ee, root = compiled("offset")
    chain = extract_chain(model, ee, root=root, data=data)
    qpos = model.jnt_qposadr[[model.joint(n).id for n in chain.names]]
    body = model.body(ee).id

    def ee_at(q):
        data.qpos[qpos] = q
        mujoco.mj_forward(model, data)
        return data.xpos[body].copy()
    return chain, ee_at


def run(controller, ee_at, goal_of_tick, ticks):
    """Kinematic loop; returns per tick (events' modalities, MuJoCo ee distance to that tick's goal)."""
    q, velocity, log = np.zeros(7), np.zeros(7), []
    controller.reset({"joint": q})
    for tick in range(ticks):
        goal = goal_of_tick(tick)
        controller.write_goal(GoalSet(ee_position=goal))
        distance = float(np.linalg.norm(ee_at(q) - goal))
        velocity = controller.step({"joint": q, "joint_vel": velocity})[2:9]
        log.append(([e.modality for e in controller.events], distance))
        q = q + velocity / 30.0
    return log


def test_goal_reached_after_n_ticks_and_re_armed_by_a_nearby_new_goal():
    chain, ee_at = offset_arm()
    controller = standalone_arm(chain, arm=ArmParams(velocity_precision=1e-4),
                                events=EventParams(ee_tolerance=TOLERANCE, reached_ticks=TICKS))
    first = ee_at(np.array([0.3, 0.4, -0.2, -0.8, 0.2, 0.9, 0.1]))
    second = first + np.array([0.0, 0.0, 0.01])             # within the tolerance of the first
    switch = 200
    log = run(controller, ee_at, lambda tick: first if tick < switch else second, 300)
    fired = [tick for tick, (events, _) in enumerate(log) if "arm.goal_reached" in events]
    assert len(fired) == 2 and fired[0] < switch <= fired[1]
    under = 0                                               # the first: the N-th tick within the tolerance
    for _, distance in log[:fired[0] + 1]:
        under = under + 1 if distance < TOLERANCE else 0
    assert under == TICKS
    # the new goal re-armed the event: already within the tolerance, it fires on the N-th tick after it
    assert fired[1] == switch + TICKS - 1
    assert all(distance < TOLERANCE for _, distance in log[switch:fired[1] + 1])
    assert not any("arm.timeout" in events for events, _ in log)


def test_an_unreachable_goal_ends_in_one_timeout_event():
    chain, ee_at = offset_arm()
    params = EventParams(ee_tolerance=TOLERANCE, stall_ticks=30, min_progress=0.02, timeout_ticks=400)
    controller = standalone_arm(chain, arm=ArmParams(velocity_precision=1e-4), events=params)
    far = ee_at(np.zeros(7)) + np.array([3.0, 0.0, 0.0])     # 3 m beyond a fixed arm of < 1 m
    log = run(controller, ee_at, lambda tick: far, 300)
    fired = [tick for tick, (events, _) in enumerate(log) if "arm.timeout" in events]
    assert len(fired) == 1
    assert not any("arm.goal_reached" in events for events, _ in log)
    # replay of the stall rule on the sensed errors (the tick's reading is the pre-step state)
    best, best_at, expected = np.inf, 0, None
    for count, (_, distance) in enumerate(log, start=1):
        error = distance / TOLERANCE
        if error < best * (1 - params.min_progress):
            best, best_at = error, count
        if count - best_at >= params.stall_ticks or count >= params.timeout_ticks:
            expected = count - 1
            break
    assert fired[0] == expected


def test_a_grasp_goal_is_reached_once_the_hand_holds():
    """A goal that asks to grasp is reached when the hand holds, not when it arrives: at the target
    while closing, its goal reached events were ignored by the grasp step and unsettled the skill
    level's belief."""
    chain, ee_at = offset_arm()
    controller = standalone_arm(chain, arm=ArmParams(velocity_precision=1e-4),
                                events=EventParams(ee_tolerance=TOLERANCE, reached_ticks=TICKS))
    goal = ee_at(np.array([0.3, 0.4, -0.2, -0.8, 0.2, 0.9, 0.1]))
    q, velocity, hold_from = np.zeros(7), np.zeros(7), 200
    controller.reset({"joint": q})
    controller.write_goal(GoalSet(ee_position=goal, gripper=1.0))
    fired, within = [], []
    for tick in range(260):
        controller.graph.observe(controller.handles.ports.is_holding, [1.0 if tick >= hold_from else 0.0])
        within.append(np.linalg.norm(ee_at(q) - goal) < TOLERANCE)
        velocity = controller.step({"joint": q, "joint_vel": velocity})[2:9]
        if "arm.goal_reached" in [e.modality for e in controller.events]:
            fired.append(tick)
        q = q + velocity / 30.0
    assert all(within[hold_from - 50:])                     # at the target long before the hand holds
    assert fired == [hold_from + TICKS - 1]


def test_the_goal_check_computes_goal_error_as_its_numpy_definition_bit_for_bit():
    """GoalCheck (run every tick on Python floats) against the numpy definitions of each term,
    with models.quaternion.angle_between as the orientation's oracle, on random states and goals."""
    from fg_engine.angles import wrap
    from models import quaternion
    from models.haif.events import GoalCheck, SensedState

    rng = np.random.default_rng(7)
    params = EventParams()
    for _ in range(200):
        joints = rng.normal(0.0, 3.0, 7)
        joints[rng.random(7) < 0.3] = np.nan
        goal = GoalSet(ee_position=rng.normal(size=3), ee_orientation=rng.normal(size=4), joints=joints,
                       base_position=rng.normal(size=2), base_heading=rng.uniform(-3, 3))
        sensed = SensedState(rng.normal(size=3), rng.normal(size=4), rng.normal(0.0, 3.0, 7), rng.normal(size=3))
        fixed = ~np.isnan(goal.joints)
        expected = max([np.linalg.norm(sensed.ee_position - goal.ee_position) / params.ee_tolerance,
                        quaternion.angle_between(sensed.ee_quaternion, goal.ee_orientation) / params.orientation_tolerance]
                       + ([np.max(np.abs(wrap(sensed.joints[fixed] - goal.joints[fixed]))) / params.joint_tolerance]
                          if fixed.any() else [])
                       + [np.linalg.norm(sensed.base_pose[:2] - goal.base_position) / params.base_tolerance,
                          abs(float(wrap(sensed.base_pose[2] - goal.base_heading))) / params.heading_tolerance])
        assert GoalCheck(goal, params)(sensed) == float(expected)
        # each term alone too (the max above shows one of them)
        position_only = GoalCheck(GoalSet(ee_position=goal.ee_position), params)(sensed)
        assert position_only == float(np.linalg.norm(sensed.ee_position - goal.ee_position) / params.ee_tolerance)
