"""The fridge door's open skill: its goal table against hand-computed geometry and MuJoCo's own hinge
kinematics, and a scripted run (the baseline agent from the door's stand) that swings the real door
past the benchmark's open threshold by pulling its handle."""
import dataclasses

import mujoco
import numpy as np
import pytest

from models import quaternion as quat
from models.agent.facts import ArticulationFacts, JointKind
from models.skills.articulation import close_door, door_stand, open_door
from models.skills.steps import Signal
from tasks.env import SetTableEnv

ARC = (0.45, 0.9, 1.35, 1.8)


def _fridge():
    # hinge on the z axis through the origin, handle 0.5 m from it, front facing -y (the room);
    # the door swings out into the room (axis -z)
    return ArticulationFacts("fridge", JointKind.HINGE, axis=[0, 0, -1], anchor=[0, 0, 0], handle=[0.5, 0, 1.0],
                             front=[0, -1, 0], q=0.0, open_at=1.42, closed_at=0.15, upper=2.36)


def test_open_door_pulls_the_handle_round_the_hinge_from_one_heading():
    skill = open_door("open_fridge", _fridge(), q=0.0)
    steps = {st.name: st for st in skill.steps}
    assert list(steps) == ["stand", "approach", "reach", "grasp"] + [f"arc_{k}" for k in range(len(ARC))] + [
        "release", "back_off", "clear"]
    # the stand: 0.8 m out of the closed handle (front -y) and 0.5 m towards the hinge (-x), facing the handle
    np.testing.assert_allclose(steps["stand"].goal.base_position, [0.0, -0.8], atol=1e-12)
    heading = np.arctan2(0.8, 0.5)
    assert steps["stand"].goal.base_heading == pytest.approx(heading)
    assert steps["grasp"].goal.gripper == 1.0 and steps["grasp"].ends_on is Signal.GRASPED
    assert steps["grasp"].fails_on == (Signal.GRASP_FAILED, Signal.TIMEOUT)          # the one failure
    assert steps["approach"].ends(Signal.TIMEOUT) and steps["reach"].ends(Signal.TIMEOUT)
    for k, angle in enumerate(ARC):
        arc = steps[f"arc_{k}"]
        p = arc.goal.ee_position
        assert np.hypot(p[0], p[1]) == pytest.approx(0.5) and p[2] == pytest.approx(1.0)
        assert np.arctan2(-p[1], p[0]) == pytest.approx(angle)            # swung out into the room by `angle`
        # the grasp holds a point: no hand orientation; the base keeps the stand's heading
        assert arc.goal.ee_orientation is None and arc.goal.base_position is None
        assert arc.goal.base_heading == pytest.approx(heading)
        # a stalled pull goes on to the next point instead of failing the skill; twice the tolerance
        assert arc.ends(Signal.TIMEOUT) and arc.fails_on == () and arc.goal.tolerance == 2.0
    assert steps["release"].goal.gripper == -1.0
    # once the door has moved nothing fails the skill (a failure made the task level open it again)
    assert all(steps[n].fails_on == () and steps[n].ends(Signal.TIMEOUT) for n in ("release", "back_off", "clear"))
    clear = steps["clear"].goal           # 1.4 m before the opening's centre (x 0.25), facing it (+y)
    np.testing.assert_allclose(clear.base_position, [0.25, -1.4], atol=1e-12)
    assert clear.base_heading == pytest.approx(np.pi / 2)


def test_close_door_pulls_the_handle_back_from_the_open_stand():
    skill = close_door("close_fridge", _fridge(), q=2.2)
    steps = {st.name: st for st in skill.steps}
    angles = (1.75, 1.3, 0.85, 0.4, 0.0)               # every 0.45 rad down, then shut
    assert list(steps) == ["stand", "approach", "reach", "grasp"] + [f"arc_{k}" for k in range(len(angles))] + [
        "release", "back_off"]
    np.testing.assert_allclose(steps["stand"].goal.base_position, [0.0, -0.8], atol=1e-12)   # the open's stand
    handle = np.array([0.5 * np.cos(2.2), -0.5 * np.sin(2.2), 1.0])
    np.testing.assert_allclose(steps["grasp"].goal.ee_position, handle, atol=1e-12)
    heading = np.arctan2(handle[1] + 0.8, handle[0])            # facing the open door's handle
    for k, angle in enumerate(angles):
        arc = steps[f"arc_{k}"]
        np.testing.assert_allclose(arc.goal.ee_position, [0.5 * np.cos(angle), -0.5 * np.sin(angle), 1.0],
                                   atol=1e-12)
        assert arc.goal.base_heading == pytest.approx(heading) and arc.ends(Signal.TIMEOUT)
        # the points on the way are waypoints (twice the tolerance); the door is closed at the last
        assert arc.goal.tolerance == (2.0 if k + 1 < len(angles) else 1.0)
    assert steps["release"].goal.gripper == -1.0


@pytest.fixture(scope="module")
def set_table():
    env = SetTableEnv(split="train", index=0)
    _, info = env.reset(seed=0)
    yield env, info
    env.close()


def _door(env):
    return next(a for a in env.privileged.articulations if a.kind == "door")


def test_arc_points_are_the_handle_where_mujoco_puts_it(set_table):
    env, info = set_table
    door = _door(env)
    art = info["facts"].articulation(door.body)
    skill = open_door("open_fridge_door", art, art.q)
    model, data = env.model, env.data
    adr = model.jnt_qposadr[model.joint(door.joint).id]
    saved = data.qpos.copy()
    try:
        for k, angle in enumerate(ARC):
            data.qpos[adr] = angle
            mujoco.mj_kinematics(model, data)
            handle = data.site_xpos[model.site(door.handle).id]
            np.testing.assert_allclose(skill.steps[4 + k].goal.ee_position, handle, atol=1e-9)
    finally:
        data.qpos[:] = saved
        mujoco.mj_forward(model, data)


def test_baseline_pulls_the_real_door_open_from_its_stand():
    """The apple's stages only (open fridge, pick, place, close), the base put at the door's stand."""
    from tasks.baseline.agent import BaselineAgent
    env = SetTableEnv(split="train", index=0)
    obs, info = env.reset(seed=0)
    facts = info["facts"]
    k = next(j for j, t in enumerate(facts.targets) if t.start_inside == _door(env).body)
    stages = tuple(dataclasses.replace(s, target=0 if s.target is not None else None) for s in facts.stages
                   if s.target == k or s.articulation == _door(env).body)
    facts = dataclasses.replace(facts, targets=(facts.targets[k],), stages=stages)
    door = _door(env)
    assert env.control.place_base(*door_stand(facts.articulation(door.body)))
    obs = env.robot.observe()
    agent = BaselineAgent()
    agent.reset(obs, dict(info, facts=facts))
    model, data = env.model, env.data
    hand, link, site = model.body("gripper_link").id, model.body(door.body).id, model.site(door.handle).id
    held, q, spans, turns = set(), [], [], []
    for step in range(700):
        obs, *_ = env.step(agent.step(obs))
        held.add(env.robot.held)
        q.append(env.world.joint(door.joint))
        if env.robot.held == door.body:
            # the grasp holds the handle by a point: its distance to the hand is kept, the hand's
            # orientation relative to the door is not (MuJoCo's own poses)
            spans.append(np.linalg.norm(data.site_xpos[site] - data.xpos[hand]))
            turns.append(quat.angle_between(quat.multiply(quat.conjugate(data.xquat[hand]), data.xquat[link]),
                                            np.array([1.0, 0.0, 0.0, 0.0])))
        if q[-1] >= 1.42 and env.robot.held is None:
            break
    assert door.body in held                           # opened by its handle, let go once open
    assert q[-1] >= 1.42 and step < 699                # past the benchmark's open threshold within 700 steps
    assert np.ptp(spans) < 0.01 and np.ptp(turns) > 0.3
    assert agent.current.skill.name == "open_fridge_door"
    env.close()
