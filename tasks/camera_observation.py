"""The robot's RGB-D cameras as observation entries, rendered on their own clock.

With cameras on, every observation carries, per camera c in ("head", "arm") (DESIGN.md section 9,
plain numpy, world frame):

    c_rgb (s, s, 3) uint8, c_depth (s, s) float32 metres (along the optical axis, max_depth = empty),
    c_intrinsics (4,) [fx, fy, cx, cy] in pixels (principal point from the image's top-left corner,
        pixel centres at +0.5; models.vbgs.PinholeIntrinsics),
    c_pose (4, 4) camera-to-world (rotation columns are the camera axes: it looks along -z, y up),
    c_self (s, s) uint8, 1 on pixels whose point lies on the robot's own links or on the held object,

and `camera_fresh` (1,): 1.0 when the images were rendered for this observation, 0.0 when they are
the last render's (stale). Images are rendered only at the steps of the camera clock, env steps
0, every, 2 every, ... (step 0 is the reset's observation): an agent whose map level runs every
`every` control steps sets the same period, so the cameras render exactly when its map is due.

`c_self` is the robot's self filter (as a real robot's driver computes from its URDF and joint
states, e.g. ROS's robot_self_filter, with attached objects): a pixel is marked when its point
lies within `margin` of the bounding box (MuJoCo's geom_aabb, in the geom's frame) of a geom of
the robot or of the held free object (a held handle's door or drawer stays in view: it is scene).
The box tests run in one numba pass over the points (about 1 ms for a 128 x 128 frame against the
robot's 19 geoms, against 22 ms for the (geoms, points, 3) einsum it replaces; the same pixels).
"""
from __future__ import annotations

import mujoco
import numba
import numpy as np
from gymnasium import spaces

from models.vbgs.camera import PinholeIntrinsics

CAMERAS = ("head", "arm")
SELF_MARGIN = 0.03           # m around the robot's and the held object's geom boxes


class CameraClockError(ValueError):
    """A camera period that is not a positive integer."""


def camera_spaces(size: int, max_depth: float) -> dict[str, spaces.Space]:
    """The observation-space entries of the cameras (see the module docstring)."""
    parts: dict[str, spaces.Space] = {}
    for camera in CAMERAS:
        parts[f"{camera}_rgb"] = spaces.Box(0, 255, (size, size, 3), dtype=np.uint8)
        parts[f"{camera}_depth"] = spaces.Box(0.0, max_depth, (size, size), dtype=np.float32)
        parts[f"{camera}_intrinsics"] = spaces.Box(-np.inf, np.inf, (4,), dtype=np.float64)
        parts[f"{camera}_pose"] = spaces.Box(-np.inf, np.inf, (4, 4), dtype=np.float64)
        parts[f"{camera}_self"] = spaces.Box(0, 1, (size, size), dtype=np.uint8)
    parts["camera_fresh"] = spaces.Box(0.0, 1.0, (1,), dtype=np.float64)
    return parts


class SelfFilter:
    """Marks points on the robot's geoms (every geom under `base_link`) or on a held body's geoms:
    inside the geom's bounding box grown by `margin`, at the geoms' current poses."""

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData, margin: float = SELF_MARGIN) -> None:
        self.model, self.data, self.margin = model, data, float(margin)
        root = model.body_rootid[model.body("base_link").id]
        self.robot_geoms = np.flatnonzero(model.body_rootid[model.geom_bodyid] == root)

    def geoms(self, held_body: int | None) -> np.ndarray:
        if held_body is None:
            return self.robot_geoms
        return np.concatenate([self.robot_geoms, np.flatnonzero(self.model.geom_bodyid == held_body)])

    def inside(self, points: np.ndarray, held_body: int | None = None) -> np.ndarray:
        """points (n, 3) world -> bool (n,)."""
        geoms = self.geoms(held_body)
        aabb = self.model.geom_aabb[geoms]                                 # (g, 6): centre, half sizes (geom frame)
        rotations = self.data.geom_xmat[geoms].reshape(-1, 3, 3)
        centres = self.data.geom_xpos[geoms] + np.einsum("gij,gj->gi", rotations, aabb[:, :3])
        # only points within the sphere around every box are tested box by box
        middle = 0.5 * (centres.min(axis=0) + centres.max(axis=0))
        reach = (np.linalg.norm(centres - middle, axis=1) + np.linalg.norm(aabb[:, 3:], axis=1)).max() + self.margin
        near = np.flatnonzero(np.einsum("ni,ni->n", points - middle, points - middle) <= reach ** 2)
        inside = np.zeros(len(points), dtype=bool)
        _inside_boxes(np.ascontiguousarray(points, dtype=float), near, np.ascontiguousarray(centres),
                      np.ascontiguousarray(rotations), np.ascontiguousarray(aabb[:, 3:] + self.margin), inside)
        return inside


@numba.njit(cache=True)
def _inside_boxes(points, near, centres, rotations, bounds, inside):
    """inside[n] = True for the points `near` (m,) of points (n, 3) that lie in some box: centre
    (g, 3), rotation (g, 3, 3) box-to-world, half sizes `bounds` (g, 3); |R^T (p - c)| <= bounds
    axis by axis, summed as in the einsum it replaces. A box is skipped when the point is outside
    its circumscribed sphere (grown by a relative 1e-6, so round-off never skips a box that holds it)."""
    g = centres.shape[0]
    radius2 = np.empty(g)
    for b in range(g):
        radius2[b] = (bounds[b, 0] ** 2 + bounds[b, 1] ** 2 + bounds[b, 2] ** 2) * (1.0 + 1e-6) + 1e-12
    for a in range(near.shape[0]):
        n = near[a]
        for b in range(g):
            d0, d1, d2 = points[n, 0] - centres[b, 0], points[n, 1] - centres[b, 1], points[n, 2] - centres[b, 2]
            if d0 * d0 + d1 * d1 + d2 * d2 > radius2[b]:
                continue
            r = rotations[b]
            if (abs(r[0, 0] * d0 + r[1, 0] * d1 + r[2, 0] * d2) <= bounds[b, 0]
                    and abs(r[0, 1] * d0 + r[1, 1] * d1 + r[2, 1] * d2) <= bounds[b, 1]
                    and abs(r[0, 2] * d0 + r[1, 2] * d1 + r[2, 2] * d2) <= bounds[b, 2]):
                inside[n] = True
                break


class CameraObserver:
    """Renders `robot`'s head and arm cameras every `every` env steps into observation entries.

    held_body: () -> the body id of the held free object, or None."""

    def __init__(self, robot, model: mujoco.MjModel, data: mujoco.MjData, every: int, size: int, max_depth: float,
                 held_body) -> None:
        if int(every) != every or every < 1:
            raise CameraClockError(f"camera_every must be a positive integer, got {every!r}")
        self.robot, self.model, self.data, self.every = robot, model, data, int(every)
        self.size, self.max_depth, self.held_body = int(size), float(max_depth), held_body
        self.self_filter = SelfFilter(model, data)
        self.renders = 0                       # render passes so far (one per camera per rendered step)
        self._entries: dict[str, np.ndarray] = {}
        self._ray_cache: dict[tuple[float, ...], np.ndarray] = {}

    def due(self, step: int) -> bool:
        return step % self.every == 0

    def entries(self, step: int) -> dict[str, np.ndarray]:
        """The camera entries for env step `step`: rendered now when due, else the last ones, stale."""
        if self.due(step) or not self._entries:
            self._entries = {}
            for camera in CAMERAS:
                self._entries.update(self._render(camera))
            return {**self._entries, "camera_fresh": np.array([1.0])}
        # stale: copies of the last render (an observation never shares arrays with another)
        return {**{key: value.copy() for key, value in self._entries.items()}, "camera_fresh": np.array([0.0])}

    def _render(self, camera: str) -> dict[str, np.ndarray]:
        name = f"{camera}_camera"
        rgb, depth = self.robot.rgbd(name)
        self.renders += 1
        depth = np.clip(depth, 0.0, self.max_depth)
        cam = self.model.camera(name).id
        focal = 0.5 * self.size / np.tan(0.5 * np.deg2rad(self.model.cam_fovy[cam]))
        intrinsics = np.array([focal, focal, 0.5 * self.size, 0.5 * self.size])
        pose = np.eye(4)
        pose[:3, :3] = self.data.cam_xmat[cam].reshape(3, 3)
        pose[:3, 3] = self.data.cam_xpos[cam]
        return {f"{camera}_rgb": rgb, f"{camera}_depth": depth.astype(np.float32),
                f"{camera}_intrinsics": intrinsics, f"{camera}_pose": pose,
                f"{camera}_self": self._self_mask(depth, intrinsics, pose)}

    def _self_mask(self, depth: np.ndarray, intrinsics: np.ndarray, pose: np.ndarray) -> np.ndarray:
        valid = (depth < self.max_depth).reshape(-1)
        local = _valid_pixel_points(self._rays(intrinsics), np.ascontiguousarray(depth).reshape(-1), valid)
        points = pose[:3, 3] + local @ pose[:3, :3].T
        mask = np.zeros(depth.size, dtype=np.uint8)
        mask[valid] = self.self_filter.inside(points, self.held_body())
        return mask.reshape(depth.shape)

    def _rays(self, intrinsics: np.ndarray) -> np.ndarray:
        """Per pixel (row-major) the camera-frame point at unit depth, (s * s, 3); kept per intrinsics."""
        key = tuple(float(value) for value in intrinsics)
        if key not in self._ray_cache:
            rays = PinholeIntrinsics(self.size, self.size, *key).rays()
            self._ray_cache[key] = np.ascontiguousarray(rays.reshape(-1, 3))
        return self._ray_cache[key]


@numba.njit(cache=True)
def _valid_pixel_points(rays, depth, valid):
    """rays (p, 3) times depth (p,) at the `valid` (p,) pixels, in pixel order: (valid.sum(), 3)."""
    out = np.empty((np.count_nonzero(valid), 3))
    m = 0
    for i in range(rays.shape[0]):
        if valid[i]:
            d = np.float64(depth[i])
            out[m, 0], out[m, 1], out[m, 2] = rays[i, 0] * d, rays[i, 1] * d, rays[i, 2] * d
            m += 1
    return out
