"""A rerun recording of one episode, written offline (`rerun rrd print FILE` reads it back).

`EpisodeRecorder` is the episode runner's observer: called after every step with the environment,
the observation, the action and the agent, it logs on the `step` timeline

- `camera/head/rgb`, `camera/head/depth`, `camera/arm/rgb`: rendered every `camera_every` steps
  (from the observation when the environment has cameras on, else rendered for the recording);
- `robot/base` (the base pose as a point and a heading arrow), `robot/ee` (the end-effector point);
- `objects/<name>`: every free object's centre, every `objects_every` steps;
- from the agent's `telemetry()` when it has one: `plan/path` (the navigation path), `skill` (the
  active skill and goal, as text), `goal/ee`, `goal/base`, `free_energy/<level>` (scalars), and
  once, at the first step, the hierarchy graph under `graph`;
- with a perception map (`--map vbgs`, telemetry "map"): `map/ellipsoids`, the mixture's components
  as their `MAP_SIGMAS`-standard-deviation ellipsoids coloured by each component's colour, after
  the map has absorbed new frames, at most every `map_every` steps.
"""
from __future__ import annotations

import numpy as np

CAMERA_ENTITIES = (("head", True), ("arm", False))     # (camera, log its depth too)
MAP_SIGMAS = 2.0                                       # the obstacle query's ellipsoids (models.vbgs)


def ellipsoids(means: np.ndarray, covariances: np.ndarray, sigmas: float = MAP_SIGMAS):
    """Per component (m,): half sizes (m, 3) = sigmas * sqrt(eigenvalues) and the rotation of its
    principal axes as quaternions (m, 4) x-y-z-w (rerun's order)."""
    from scipy.spatial.transform import Rotation

    variances, axes = np.linalg.eigh(np.asarray(covariances, float).reshape(-1, 3, 3))
    axes[np.linalg.det(axes) < 0, :, 2] *= -1.0            # a proper rotation (eigenvectors' signs are free)
    quaternions = Rotation.from_matrix(axes).as_quat() if len(axes) else np.zeros((0, 4))
    return sigmas * np.sqrt(np.maximum(variances, 0.0)), quaternions


class EpisodeRecorder:
    def __init__(self, path: str, camera_every: int = 10, objects_every: int = 10, map_every: int = 60) -> None:
        import rerun as rr

        self._rr = rr
        self.stream = rr.RecordingStream(application_id="aif_episode")
        self.stream.save(path)
        self.path, self.camera_every, self.objects_every = path, int(camera_every), int(objects_every)
        self.map_every = int(map_every)
        self._graph_logged = False
        self._map_logged = (-1, -np.inf)           # (map frames, step) of the last logged map

    def __call__(self, env, obs: dict, action: np.ndarray, agent) -> None:
        rr, rec = self._rr, self.stream
        env = env.unwrapped
        step = int(env.steps)
        rec.set_time("step", sequence=step)
        x, y, yaw = obs["base_pose"]
        rec.log("robot/base", rr.Arrows3D(origins=[[x, y, 0.05]], vectors=[[0.4 * np.cos(yaw), 0.4 * np.sin(yaw), 0.0]]))
        rec.log("robot/ee", rr.Points3D([obs["ee_pos"]], radii=0.02))
        if step % self.camera_every == 0 or step == 1:
            self._log_cameras(env, obs)
        if step % self.objects_every == 0 or step == 1:
            for spec in env.episode.objects:
                rec.log(f"objects/{spec.name}", rr.Points3D([env.world.position(spec.name)], radii=0.03))
        telemetry = agent.telemetry() if hasattr(agent, "telemetry") else {}
        self._log_telemetry(telemetry)
        if "map" in telemetry:
            self._log_map(telemetry["map"], step)

    def _log_map(self, mixture: dict, step: int) -> None:
        frames, last_step = self._map_logged
        if mixture["frames"] == frames or step - last_step < self.map_every:
            return
        half_sizes, quaternions = ellipsoids(mixture["means"], mixture["covariances"])
        colours = (np.clip(mixture["colours"], 0.0, 1.0) * 255).astype(np.uint8)
        self.stream.log("map/ellipsoids", self._rr.Ellipsoids3D(centers=mixture["means"], half_sizes=half_sizes,
                                                                 quaternions=quaternions, colors=colours,
                                                                 fill_mode="solid"))
        self._map_logged = (mixture["frames"], step)

    def _log_cameras(self, env, obs: dict) -> None:
        rr, rec = self._rr, self.stream
        for camera, with_depth in CAMERA_ENTITIES:
            if f"{camera}_rgb" in obs:
                rgb, depth = obs[f"{camera}_rgb"], obs[f"{camera}_depth"]
            else:
                rgb, depth = env.robot.rgbd(f"{camera}_camera")
            rec.log(f"camera/{camera}/rgb", rr.Image(rgb))
            if with_depth:
                rec.log(f"camera/{camera}/depth", rr.DepthImage(depth, meter=1.0))

    def _log_telemetry(self, telemetry: dict) -> None:
        rr, rec = self._rr, self.stream
        path = telemetry.get("plan_path")
        if path is not None and len(path):
            points = np.column_stack([np.asarray(path, float), np.full(len(path), 0.02)])
            rec.log("plan/path", rr.LineStrips3D([points]))
        if "skill" in telemetry:
            rec.log("skill", rr.TextLog(str(telemetry["skill"])))
        for key, entity in (("goal_ee", "goal/ee"), ("goal_base", "goal/base")):
            goal = telemetry.get(key)
            if goal is not None:
                goal = np.asarray(goal, float)
                point = goal if goal.size == 3 else np.array([goal[0], goal[1], 0.05])
                rec.log(entity, rr.Points3D([point], radii=0.04))
        for level, value in telemetry.get("free_energy", {}).items():
            if np.isfinite(value):
                rec.log(f"free_energy/{level}", rr.Scalars(float(value)))
        graph = telemetry.get("graph")
        if graph is not None and not self._graph_logged:
            from fg_engine.export.recording import log_graph

            log_graph(rec, graph, root="graph")
            self._graph_logged = True

    def close(self) -> None:
        self.stream.flush()
        self.stream.disconnect()
