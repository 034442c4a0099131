"""Episodes: deterministic from (task, split, index), split by floor plan, 25-30 non-overlapping
objects on receptacles (drawers and the fridge shelf included), the tasks' targets, and a robot
start that the seed fixes and that MuJoCo finds collision-free."""
from __future__ import annotations

import os
import subprocess
import sys

import mujoco
import numpy as np
import pytest
from conftest import SPLIT_NAMES, TASK_NAMES

from robots.fetch import ARM_REST, fetch_spec
from tasks.context import layout_context
from tasks.episode_spec import EpisodeError, layout_of
from tasks.episode_generation import make_episode, robot_start
from tasks.scene import episode_with_robot, initial_state, scene_apartment
from tasks.collision_groups import GROUP_OBJECT

MACROS = {"train": {0, 1, 2}, "val": {3}, "test": {4}}


def _compiled_scene(episode, pose=None):
    model, data, robot = episode_with_robot(episode)
    if pose is not None:
        robot.set_base_pose(*pose)
    mujoco.mj_forward(model, data)
    return model, data, robot


def test_the_same_key_gives_the_same_episode():
    first = make_episode("TidyHouse", "val", 4)
    make_episode.cache_clear()
    layout_context.cache_clear()
    again = make_episode("TidyHouse", "val", 4)
    assert again == first and again is not first
    assert make_episode("TidyHouse", "val", 5) != first


def test_episodes_and_starts_are_the_same_in_a_fresh_interpreter():
    code = ("from tasks.episode_generation import make_episode, robot_start; e = make_episode('SetTable', 'test', 9); "
            "print(repr(e)); print(repr(robot_start(e, 4)))")
    env = dict(os.environ, PYTHONHASHSEED="123")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, env=env).stdout
    episode = make_episode("SetTable", "test", 9)
    assert out.splitlines() == [repr(episode), repr(robot_start(episode, 4))]


def test_splits_use_their_floor_plans_and_every_layout_in_turn():
    for split, macros in MACROS.items():
        seen = [layout_of(split, i) for i in range(21 * len(macros))]
        assert {macro for macro, _ in seen} == macros
        assert len(set(seen)) == 21 * len(macros)
        assert layout_of(split, 21 * len(macros) + 4) == seen[4]
        for index in (0, 17, 21 * len(macros) + 1):
            episode = make_episode("SetTable", split, index)
            assert (episode.macro, episode.micro) == layout_of(split, index) and episode.split == split


@pytest.mark.parametrize("bad", [("Cook", "train", 0), ("SetTable", "holdout", 0), ("SetTable", "val", -1),
                                 ("SetTable", "val", 1.5)])
def test_bad_keys_raise_episode_error(bad):
    with pytest.raises(EpisodeError):
        make_episode(*bad)


def test_objects_rest_on_surfaces_without_touching_each_other(sample_episodes):
    robot_bodies = {fetch_spec().compile().body(b).name for b in range(1, fetch_spec().compile().nbody)}
    containers = {"drawer": 0, "fridge": 0}
    for episode in sample_episodes:
        assert 25 <= len(episode.objects) <= 30
        names = [spec.name for spec in episode.objects]
        assert len(set(names)) == len(names) and not set(names) & robot_bodies
        context = layout_context(episode.macro, episode.micro, episode.articulation)
        for spec in episode.objects:
            surface = context.surfaces[spec.receptacle]
            u, v, h = surface.to_local(np.array([spec.pos]))[0]
            assert abs(u) < surface.half[0] and abs(v) < surface.half[1] and 0 < h < surface.clearance
            containers[surface.kind] = containers.get(surface.kind, 0) + 1
        model, data, _ = _compiled_scene(episode)
        objects = model.geom_group == GROUP_OBJECT
        for contact in data.contact[:data.ncon]:       # objects start 2 mm above their surface
            assert not (objects[contact.geom1] or objects[contact.geom2]), episode
    assert containers["drawer"] > 0 and containers["fridge"] > 0


def test_targets_follow_each_task(sample_episodes):
    for episode in sample_episodes:
        context = layout_context(episode.macro, episode.micro, episode.articulation)
        kinds = {name: surface.kind for name, surface in context.surfaces.items()}
        routes = [(kinds[t.start_receptacle], kinds[t.goal_receptacle]) for t in episode.targets]
        objects = {spec.name for spec in episode.objects}
        assert {t.object for t in episode.targets} <= objects
        for target in episode.targets:
            np.testing.assert_allclose(target.start, episode.object(target.object).pos)
        if episode.task == "TidyHouse":
            assert len(episode.targets) == 5 and routes == [("open", "open")] * 5
            assert all(t.start_receptacle != t.goal_receptacle for t in episode.targets)
            assert episode.articulation == () and episode.max_steps == 5000
        elif episode.task == "PrepareGroceries":
            assert routes == [("fridge", "open"), ("fridge", "open"), ("open", "fridge")]
            assert all(t.goal_receptacle.startswith("counter") for t in episode.targets[:2])
            assert episode.targets[2].start_receptacle.startswith("counter")
            assert episode.articulation == (("fridge_door_hinge", 2.356),) and episode.max_steps == 4000
        else:
            bowl, apple = episode.targets
            assert [episode.object(t.object).kind for t in episode.targets] == ["024_bowl", "013_apple"]
            assert routes == [("drawer", "open"), ("fridge", "open")]
            assert bowl.goal_receptacle == apple.goal_receptacle and bowl.goal_receptacle.startswith("table")
            assert episode.articulation == () and episode.max_steps == 4500
            assert [s.name for s in episode.stages][0] == "open_drawer"
            assert episode.stages[0].articulation.body == context.apartment.receptacle(bowl.start_receptacle).furniture


def test_initial_state_sets_the_articulation_and_the_robot_registers_everything():
    for task, hinge in (("PrepareGroceries", 2.356), ("SetTable", 0.0)):
        episode = make_episode(task, "test", 2)
        model, data, robot = _compiled_scene(episode, robot_start(episode, 0))
        assert data.qpos[model.joint("fridge_door_hinge").qposadr[0]] == pytest.approx(hinge)
        drawers = [j for j in range(model.njnt) if model.joint(j).name.endswith("_slide")]
        assert len(drawers) >= 3 and all(data.qpos[model.jnt_qposadr[j]] == 0.0 for j in drawers)
        for spec in episode.objects:                      # objects compiled at their start poses
            np.testing.assert_allclose(data.xipos[model.body(spec.name).id], spec.pos, atol=1e-9)
        np.testing.assert_allclose(robot.observe()["joint"], ARM_REST, atol=1e-9)
        assert robot.held is None


@pytest.mark.parametrize("task", TASK_NAMES)
def test_robot_start_is_fixed_by_the_seed_and_touches_nothing(task):
    episode = make_episode(task, SPLIT_NAMES[TASK_NAMES.index(task)], 3)
    starts = [robot_start(episode, seed) for seed in range(6)]
    assert robot_start(episode, 2) == starts[2]
    assert len(set(starts)) == len(starts)
    context = layout_context(episode.macro, episode.micro, episode.articulation)
    for pose in starts:
        assert context.reach.main[tuple(context.grid.to_cell(np.array(pose[:2])))]
        model, data, _ = _compiled_scene(episode, pose)
        floor = model.geom("apartment_floor").id
        base = model.body("base_link").id
        robot_geoms = {g for g in range(model.ngeom) if model.body_rootid[model.geom_bodyid[g]] == base}
        for contact in data.contact[:data.ncon]:
            pair = {int(contact.geom1), int(contact.geom2)}
            assert not (pair & robot_geoms and floor not in pair), (pose, [model.geom(g).name for g in pair])


@pytest.mark.parametrize("index", [1, 12, 20])
def test_objects_in_a_drawer_ride_along_when_it_is_pulled_open(index):
    """Pull the bowl's drawer to 0.44 m in 1.5 s (smooth speed profile, peak 1.26 m/s^2): every
    object inside stays within 1 cm of its place in the drawer's frame (the apple does not roll)."""
    episode = make_episode("SetTable", "train", index)
    apartment = scene_apartment(episode)
    model = apartment.spec.compile()
    data = mujoco.MjData(model)
    initial_state(model, data, episode)
    mujoco.mj_step(model, data, nstep=120)
    receptacle = episode.targets[0].start_receptacle
    joint = model.joint(apartment.articulation(apartment.receptacle(receptacle).furniture).joint)
    bodies = [model.body(spec.name).id for spec in episode.objects if spec.receptacle == receptacle]
    site = model.site(f"rcp_{receptacle}").id

    def in_drawer() -> np.ndarray:
        return (data.xipos[bodies] - data.site_xpos[site]) @ data.site_xmat[site].reshape(3, 3)

    before, duration = in_drawer(), 1.5
    for step in range(int(2 * duration * 240)):
        t = step / 240
        data.qvel[joint.dofadr[0]] = 0.3 * (1 - np.cos(2 * np.pi * t / duration)) if t < duration else 0.0
        mujoco.mj_step(model, data)
    assert data.qpos[joint.qposadr[0]] > 0.4
    assert np.linalg.norm(in_drawer() - before, axis=1).max() < 0.01
