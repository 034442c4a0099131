"""Sleeping (MuJoCo's mjENBL_SLEEP, tasks.scene.enable_sleeping) must not change what the benchmark
sees: objects at rest sleep, the robot never does, and whatever touches, grasps, drags or teleports a
sleeping body wakes it. Oracles: MuJoCo's own kinematics of the same qpos with sleeping off, the
same scripted motion with sleeping off, and the geometry of the scripted motion."""
from __future__ import annotations

import robots  # noqa: F401  (GL backend before mujoco)
import mujoco
import numpy as np
import pytest

from robots.action import make_action
from robots.fetch import ARM_REST, fetch_spec
from robots.grasp import MagicGrasp
from robots.robot import FetchRobot
from tasks.env import SetTableEnv
from tasks.episode_generation import make_episode, robot_start
from tasks.handle_script import HandleScript
from tasks.scene import ROBOT_ROOT, enable_sleeping
from tasks.collision_groups import STATIC
from tasks.validation import settle
from tasks.world import SimWorld
from tasks.ycb import add_object, kind

SLEEP = int(mujoco.mjtEnableBit.mjENBL_SLEEP)
ASLEEP, AWAKE = int(mujoco.mjtSleepState.mjS_ASLEEP), int(mujoco.mjtSleepState.mjS_AWAKE)


def make_env(cls, sleeping: bool = True, index: int = 0):
    """A reset env (val split, seed 0) with sleeping as asked (the compiled scene sleeps)."""
    env = cls(split="val", index=index)
    env.reset(seed=0)
    if not sleeping:
        env.model.opt.enableflags &= ~SLEEP
        env.reset(seed=0)
    return env


def state(env, body: str) -> int:
    return int(env.data.body_awake[env.model.body(body).id])


def rest(env, steps: int) -> None:
    for _ in range(steps):
        env.step(make_action())


@pytest.fixture(scope="module")
def set_table():
    env = make_env(SetTableEnv)
    yield env
    env.close()


def test_the_scene_sleeps_but_never_the_robot(set_table):
    env = set_table
    model, data = env.model, env.data
    assert model.opt.enableflags & SLEEP
    robot_tree = model.body_treeid[model.body(ROBOT_ROOT).id]
    assert model.tree_sleep_policy[robot_tree] == mujoco.mjtSleepPolicy.mjSLEEP_NEVER
    rest(env, 30)                                   # 1 s more at rest, zero action
    objects = [spec.name for spec in env.episode.objects]
    assert all(state(env, name) == ASLEEP for name in objects)
    assert state(env, "drawer_1") == ASLEEP and state(env, "fridge_door") == ASLEEP
    assert data.ntree_awake == 1 and data.tree_awake[robot_tree] == 1
    assert all(state(env, model.body(b).name) == AWAKE for b in range(model.nbody)
               if model.body_treeid[b] == robot_tree)
    assert data.ncon <= 2                            # the resting objects' ~100 contacts are gone


def test_sleeping_poses_are_the_kinematics_of_qpos_and_predicates_agree(set_table):
    env = set_table
    model, data = env.model, env.data
    rest(env, 30)
    assert data.ntree_awake == 1
    fresh = mujoco.MjData(model)
    fresh.qpos[:] = data.qpos
    flags = model.opt.enableflags
    model.opt.enableflags = flags & ~SLEEP
    try:
        mujoco.mj_kinematics(model, fresh)
    finally:
        model.opt.enableflags = flags
    for field in ("xpos", "xquat", "xipos", "geom_xpos", "site_xpos", "xanchor", "xaxis"):
        np.testing.assert_allclose(getattr(data, field), getattr(fresh, field), atol=1e-12, err_msg=field)
    awake_world = SimWorld(model, fresh, lambda: env.robot.held)
    for stage in env.episode.stages:
        assert stage.done(env.world) == stage.done(awake_world)
        for ours, theirs in zip(stage.target(env.world), stage.target(awake_world)):
            np.testing.assert_allclose(ours, theirs, atol=1e-12)


def test_grasp_weld_alone_wakes_a_sleeping_drawer():
    """The weld is switched on without moving anything (a handle is welded at its pose, the robot
    metres away): the drawer, asleep and untouched, wakes through the equality alone."""
    env = make_env(SetTableEnv)
    try:
        env.robot.set_base_pose(*env.start_pose)
        rest(env, 15)
        assert state(env, "drawer_1") == ASLEEP
        joint = env.world.joint("drawer_1_slide")
        grasp = MagicGrasp(env.model, env.data, handles=("handle_drawer_1",), radius=100.0)
        assert grasp.try_grasp() == "drawer_1"
        mujoco.mj_step(env.model, env.data)
        assert state(env, "drawer_1") == AWAKE
        assert env.world.joint("drawer_1_slide") == pytest.approx(joint, abs=1e-9)   # not moved
    finally:
        env.close()


def test_a_grasped_sleeping_object_wakes_and_follows_the_hand():
    """The grasp (radius enlarged: the object is metres from the hand) snaps obj_5 off table_1;
    while the robot turns and swings its shoulder it stays at the end-effector point."""
    env = make_env(SetTableEnv)
    try:
        name = "obj_5"
        assert state(env, name) == ASLEEP
        grasp = MagicGrasp(env.model, env.data, graspable=(name,), radius=100.0)
        assert grasp.try_grasp() == name
        start = env.world.position(name).copy()
        for _ in range(30):
            env.robot.step(make_action(0.0, 0.5, [0.4, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]))
        assert state(env, name) == AWAKE
        assert np.linalg.norm(env.world.position(name) - env.robot.observe()["ee_pos"]) < 0.01
        assert np.linalg.norm(env.world.position(name) - start) > 0.2
    finally:
        env.close()


def _articulation(env, body: str):
    return next(stage.articulation for stage in env.episode.stages if getattr(stage, "articulation", None)
                and stage.articulation.body == body)


@pytest.mark.parametrize("body, q_goal, rate", [("drawer_1", 0.45, 0.15), ("fridge_door", 1.55, 0.4)])
def test_pulling_a_handle_moves_sleeping_parts_and_their_contents_as_awake(body, q_goal, rate):
    """SetTable val 0: the bowl obj_0 and a tuna can obj_25 lie in drawer_1; the door is closed.
    The same scripted pull with sleeping on and off ends with the same joint and object poses."""
    inside = ("obj_0", "obj_25") if body == "drawer_1" else ("obj_1",)
    results = []
    for sleeping in (True, False):
        env = make_env(SetTableEnv, sleeping)
        try:
            before = {name: env.world.position(name).copy() for name in inside}
            if sleeping:
                assert all(state(env, name) == ASLEEP for name in inside + (body,))
            art = _articulation(env, body)
            script = HandleScript(env, art)
            script.stand()
            script.grasp()
            script.move_joint(q_goal, rate)
            script.release()
            rest(env, 15)
            after = {name: env.world.position(name).copy() for name in inside}
            results.append((env.world.joint(art.joint), before, after))
        finally:
            env.close()
    (q_on, before, after_on), (q_off, _, after_off) = results
    assert abs(q_on - q_goal) < 0.03 and abs(q_on - q_off) < 0.005
    for name in inside:
        np.testing.assert_allclose(after_on[name], after_off[name], atol=0.005, err_msg=name)
    if body == "drawer_1":                            # the contents rode the drawer out
        for name in inside:
            assert np.linalg.norm(after_on[name] - before[name]) == pytest.approx(q_on, abs=0.01)
    else:                                             # the apple on the fridge shelf stayed put
        np.testing.assert_allclose(after_on["obj_1"], before["obj_1"], atol=1e-3)


def test_teleports_wake_what_they_move():
    env = make_env(SetTableEnv)
    try:
        control, world = env.control, env.world
        rest(env, 15)
        # an object lifted 5 cm above its rest falls back onto its table instead of hovering
        rest_pos = world.position("obj_5").copy()
        control.teleport_object("obj_5", rest_pos + [0.0, 0.0, 0.05])
        assert state(env, "obj_5") == AWAKE
        rest(env, 20)
        np.testing.assert_allclose(world.position("obj_5"), rest_pos, atol=3e-3)
        assert state(env, "obj_5") == ASLEEP                      # and sleeps again at rest
        # a sleeping drawer set open carries its sleeping contents, which then rest in it
        art = _articulation(env, "drawer_1")
        bowl = world.position("obj_0").copy()
        axis = env.data.xaxis[env.model.joint(art.joint).id].copy()
        control.set_articulation(art, 0.45)
        assert state(env, "drawer_1") == AWAKE and state(env, "obj_0") == AWAKE
        rest(env, 20)
        np.testing.assert_allclose(world.position("obj_0"), bowl + 0.45 * axis, atol=3e-3)
        assert world.joint(art.joint) == pytest.approx(0.45, abs=2e-3)
    finally:
        env.close()


# --- pushes, in a bare room: the Fetch on a floor with objects on the floor and on a pedestal -----
def _room(objects: dict[str, tuple[str, tuple[float, float, float]]], pedestal=None):
    """The Fetch at the origin (arm at rest) on a floor with free `objects` {name: (kind, pos)} and
    optionally a static 8 cm square stand, pedestal = (x, y, height)."""
    spec = fetch_spec()
    spec.option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    for name, (kind_name, pos) in objects.items():
        add_object(spec.worldbody, name, kind(kind_name), pos, 0.0)
    if pedestal is not None:
        x, y, height = pedestal
        geom = spec.worldbody.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.04, 0.04, height / 2],
                                       pos=[x, y, height / 2])
        STATIC.apply(geom)
    enable_sleeping(spec)
    model = spec.compile()
    data = mujoco.MjData(model)
    mujoco.mj_resetData(model, data)
    robot = FetchRobot(model, data, graspable=tuple(objects))
    robot.set_arm(ARM_REST)
    return model, data, robot


def _sleep_state(model, data, name: str) -> int:
    return int(data.body_awake[model.body(name).id])


def test_the_robot_base_pushes_a_sleeping_object_away():
    can = kind("002_master_chef_can")
    model, data, robot = _room({"can": ("002_master_chef_can", (0.7, 0.0, can.height / 2 + 0.001))})
    for _ in range(20):
        robot.step(make_action())
    start = data.xipos[model.body("can").id].copy()
    assert _sleep_state(model, data, "can") == ASLEEP
    for _ in range(60):                              # 2 s forward at 0.3 m/s: the base reaches it
        robot.step(make_action(0.3))
    assert data.xipos[model.body("can").id][0] - start[0] > 0.1
    robot.close()


def test_a_held_object_pushes_a_sleeping_object_away():
    can = kind("005_tomato_soup_can")
    model, data, robot = _room({"held": ("009_gelatin_box", (-1.0, 0.0, 0.02))})
    ee = robot.observe()["ee_pos"]
    robot.close()
    # the same room with a stand 12 cm ahead of the resting hand, a soup can on it at hand height
    top = ee[2] - can.height / 2
    model, data, robot = _room({"held": ("009_gelatin_box", (-1.0, 0.0, 0.02)),
                                "can": ("005_tomato_soup_can", (ee[0] + 0.12, ee[1], top + can.height / 2 + 0.001))},
                               pedestal=(ee[0] + 0.12, ee[1], top))
    for _ in range(20):
        robot.step(make_action())
    assert _sleep_state(model, data, "can") == ASLEEP
    start = data.xipos[model.body("can").id].copy()
    grasp = MagicGrasp(model, data, graspable=("held",), radius=100.0)
    assert grasp.try_grasp() == "held"
    base_start = robot.observe()["base_pose"][:2].copy()
    held_geoms = set(np.flatnonzero(model.geom_bodyid == model.body("held").id).tolist())
    can_geoms = set(np.flatnonzero(model.geom_bodyid == model.body("can").id).tolist())
    touched = False
    for _ in range(30):                              # 1 s forward at 0.2 m/s: the held box hits the can
        robot.step(make_action(0.2))
        pairs = {(int(c.geom[0]), int(c.geom[1])) for c in data.contact[:data.ncon]}
        touched |= any({a, b} & held_geoms and {a, b} & can_geoms for a, b in pairs)
    assert touched
    assert np.linalg.norm(robot.observe()["base_pose"][:2] - base_start) < 0.25   # the base stayed clear
    assert np.linalg.norm(data.xipos[model.body("can").id] - start) > 0.03
    robot.close()


def test_the_settle_check_measures_the_same_with_and_without_sleeping(monkeypatch):
    """validation.settle on three episodes: the figures with sleeping match those of the same scene
    with sleeping off (objects creep < 1 mm after they would have slept)."""
    episodes = [make_episode(task, "val", index) for task, index in (("TidyHouse", 0), ("SetTable", 3),
                                                                      ("PrepareGroceries", 7))]
    with_sleep = [settle(e, robot_start(e, 0)) for e in episodes]
    monkeypatch.setattr("tasks.scene.enable_sleeping", lambda spec: None)
    without = [settle(e, robot_start(e, 0)) for e in episodes]
    for (moved_on, depth_on, problems_on), (moved_off, depth_off, problems_off) in zip(with_sleep, without):
        assert problems_on == problems_off
        assert moved_on == pytest.approx(moved_off, abs=1e-3)
        assert depth_on == pytest.approx(depth_off, abs=1e-4)
        assert depth_on > 0.0                        # the resting objects' contacts were counted
