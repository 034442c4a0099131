"""The map level on a real episode (`--map vbgs`): the cameras render on the map's clock (renders
counted), the self mask covers the robot's and the held object's pixels (MuJoCo's segmentation
render is the oracle), the level is in the agent's graph and absorbs exactly the rendered frames,
and the controller's obstacle port holds the map's answer."""
from __future__ import annotations

import robots  # noqa: F401  (GL backend before mujoco)

import mujoco
import numpy as np
import pytest

from robots import gl
from robots.fetch_agent import make_agent
from tasks.env import SetTableEnv, TidyHouseEnv

LEVELS = {"task", "pick_place", "skill", "navigation", "whole_body"}


@pytest.fixture(autouse=True)
def _rendering():
    try:
        gl.require_rendering()
    except gl.RenderBackendError as error:
        pytest.skip(str(error))


def test_cameras_render_only_on_their_clock_and_are_marked_stale_between():
    env = SetTableEnv(split="val", index=0, cameras=True, camera_every=5)
    obs, _ = env.reset(seed=0)
    fresh, last = [obs["camera_fresh"][0]], obs
    for _ in range(11):
        obs, *_ = env.step(np.zeros(10))
        fresh.append(obs["camera_fresh"][0])
        if obs["camera_fresh"][0] == 0.0:
            np.testing.assert_array_equal(obs["head_depth"], last["head_depth"])     # the last render, stale
            assert obs["head_depth"] is not last["head_depth"]
        else:
            last = obs
        assert env.observation_space.contains(obs)
    assert fresh == [1.0, 0, 0, 0, 0, 1.0, 0, 0, 0, 0, 1.0, 0]       # env steps 0, 5, 10
    assert env.camera.renders == 2 * 3                              # head and arm, three times
    cam = env.model.camera("head_camera").id
    np.testing.assert_allclose(last["head_pose"][:3, 3], env.data.cam_xpos[cam])
    focal = 64.0 / np.tan(np.deg2rad(env.model.cam_fovy[cam]) / 2)
    np.testing.assert_allclose(last["head_intrinsics"], [focal, focal, 64.0, 64.0])
    env.close()


def _segmentation(env, camera: str) -> np.ndarray:
    """Per pixel the geom id MuJoCo's segmentation render sees (-1: none or not a geom)."""
    renderer = mujoco.Renderer(env.model, 128, 128)
    renderer.enable_segmentation_rendering()
    renderer.update_scene(env.data, camera=camera)
    seg = renderer.render()
    renderer.close()
    return np.where(seg[..., 1] == mujoco.mjtObj.mjOBJ_GEOM, seg[..., 0], -1)


def test_the_self_mask_covers_every_pixel_of_the_robot_and_of_the_held_object():
    env = TidyHouseEnv(split="val", index=0, cameras=True)
    obs, _ = env.reset(seed=0)
    name = env.episode.stages[0].object
    env.control.teleport_object(name, obs["ee_pos"])
    action = np.zeros(10)
    action[9] = 1.0                                                   # grasp
    obs, *_ = env.step(action)
    assert env.robot.held == name
    model = env.model
    robot = model.body_rootid[model.geom_bodyid] == model.body_rootid[model.body("base_link").id]
    held = model.geom_bodyid == model.body(name).id
    seen_held = 0
    for camera in ("head", "arm"):
        geom = _segmentation(env, f"{camera}_camera")
        mask = obs[f"{camera}_self"].astype(bool)
        own = (geom >= 0) & (robot | held)[np.maximum(geom, 0)]
        seen_held += int(((geom >= 0) & held[np.maximum(geom, 0)]).sum())
        assert own.sum() > 50
        assert (mask & own).sum() >= 0.99 * own.sum()                # every own pixel (edge pixels aside)
        scene = (geom >= 0) & ~own
        assert (mask & scene).sum() <= 0.05 * scene.sum()             # the scene stays in view
    assert seen_held > 20                                            # the held object is in view and masked
    env.close()


def _run(map_choice: str, steps: int):
    """The aif agent with `map_choice` on SetTable val 0 after `steps` control steps: (agent, env, obs)."""
    agent = make_agent(map=map_choice)
    env = SetTableEnv(split="val", index=0, **agent.env_options())
    obs, info = env.reset(seed=0)
    agent.reset(obs, info)
    for _ in range(steps):
        obs, *_ = env.step(agent.step(obs))
    return agent, env, obs


@pytest.fixture(scope="module")
def mapped_episode():
    run = _run("vbgs", 32)
    yield run
    run[1].close()


def test_the_map_level_is_in_the_agents_graph_only_with_the_map_on(mapped_episode):
    agent, _, _ = mapped_episode
    graph = agent.levels.graph
    assert set(graph.levels) == LEVELS | {"map"} and graph.level("map").parent is None
    assert {"head_camera", "arm_camera"} <= set(graph.ports())
    assert agent.config()["map"] == "vbgs"
    env = SetTableEnv(split="val", index=0)
    obs, info = env.reset(seed=0)
    privileged = make_agent()
    privileged.reset(obs, info)
    assert set(privileged.levels.graph.levels) == LEVELS and privileged.env_options() == {}
    env.close()


def test_the_map_absorbs_exactly_the_frames_rendered_on_its_clock(mapped_episode):
    agent, env, _ = mapped_episode
    # 33 observations (steps 0..32) with a period of 15: renders at 0, 15, 30; the map level ran at
    # agent steps 0, 15, 30, each time on the frames of that step
    assert env.unwrapped.camera.renders == 6
    assert agent.map.fed == 6 and agent.map.handles.mixture.frames == 6
    assert agent.map.handles.mixture.in_use.sum() > 100


def test_the_controllers_obstacle_port_holds_the_maps_answer(mapped_episode):
    agent, _, obs = mapped_episode
    graph = agent.levels.graph
    (port,) = graph.port_factors(agent.levels.controller.ports.obstacles)
    query = agent.map.obstacles.query                  # the map's answer (held back while aimed)
    assert port.query is agent.map.obstacles.current() and len(query.means) > 0
    plug = agent.map.handles.mixture.plug_in()
    near = np.linalg.norm(plug.means[:, :2] - obs["base_pose"][:2], axis=1) <= agent.map.settings.arm_reach + 0.5
    assert len(query.means) <= int((near & (plug.counts >= agent.map.settings.min_count)).sum())
    probes = query.means[:3] + np.array([0.0, 0.0, 1.0])
    distance, _ = query.nearest(probes)
    assert np.all(np.isfinite(distance)) and np.all(distance < 1.0)



def test_the_port_holds_no_map_obstacle_while_the_hand_or_the_base_is_aimed_or_a_part_is_worked(mapped_episode):
    """One tick after the controller gets an ee or a base goal the port's datum is the empty
    query; one tick after a goal of joints only it is the map's answer, unless the skill level is
    in a step of opening or closing a drawer or a door (the part moves; see MapObstacles)."""
    from models.goals import GoalSet
    from models.obstacles import NO_OBSTACLES

    agent, env, obs = mapped_episode
    (port,) = agent.levels.graph.port_factors(agent.levels.controller.ports.obstacles)
    goal = agent.levels.controller.goal
    before, data = goal.goal, []
    for aimed in (GoalSet(ee_position=obs["ee_pos"] + np.array([0.1, 0.0, 0.0])),
                  GoalSet(base_position=obs["base_pose"][:2] + 0.1), GoalSet(joints=obs["joint"])):
        goal.write(aimed)
        agent.step(obs)
        data.append(port.query)
    # the same joint goal while the skill level is in a step of opening the drawer: no obstacle
    step = agent.levels.skills.step
    belief = step.probs.copy()
    opening = next(s for s in step.states if s.startswith("open_drawer"))
    step.set_probs(np.eye(step.size)[step.index(opening)])
    agent.step(obs)
    data.append(port.query)
    step.set_probs(belief)
    goal.write(before)
    assert data[0] is NO_OBSTACLES and data[1] is NO_OBSTACLES
    assert data[2] is agent.map.obstacles.query and len(data[2].means) > 0
    assert data[3] is NO_OBSTACLES

def test_a_recording_draws_the_map_as_ellipsoids(mapped_episode, tmp_path):
    import shutil
    import subprocess

    from scipy.spatial.transform import Rotation

    from tasks.recording import MAP_SIGMAS, EpisodeRecorder, ellipsoids

    agent, env, obs = mapped_episode
    mixture = agent.telemetry()["map"]
    half_sizes, quaternions = ellipsoids(mixture["means"], mixture["covariances"])
    rotations = Rotation.from_quat(quaternions).as_matrix()                       # x-y-z-w, as rerun
    rebuilt = np.einsum("mij,mj,mkj->mik", rotations, (half_sizes / MAP_SIGMAS) ** 2, rotations)
    np.testing.assert_allclose(rebuilt, mixture["covariances"], atol=1e-12)
    path = tmp_path / "map.rrd"
    recorder = EpisodeRecorder(str(path))
    recorder(env, obs, np.zeros(10), agent)
    recorder.close()
    if shutil.which("rerun") is None:
        pytest.skip("the rerun command is not installed")
    printed = subprocess.run(["rerun", "rrd", "print", "-v", str(path)], capture_output=True, text=True).stdout
    assert "/map/ellipsoids@Ellipsoids3D:half_sizes" in printed and "/map/ellipsoids@Ellipsoids3D:colors" in printed


def test_vbgs_nav_routes_on_the_map_but_leaves_the_obstacle_port_empty():
    from models.obstacles import NO_OBSTACLES

    agent, env, obs = _run("vbgs-nav", 17)
    (port,) = agent.levels.graph.port_factors(agent.levels.controller.ports.obstacles)
    assert agent.map.handles.mixture.frames == 4 and port.query is NO_OBSTACLES
    assert agent.levels.navigation.route.planner is agent.map.routing.planner
    env.close()
