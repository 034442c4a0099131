"""RGB-D cameras of a robot: one cached offscreen context, one render pass per RGB-D pair.

Renders only when asked. RGB and depth are read from the same pass (mjr_readPixels fills both),
with shadows and reflections off, so a pair costs about one RGB render. Sites (markers such as
the end-effector point) are not drawn. Depth is metric
(distance along the optical axis), clipped to `max_depth`; point clouds are world frame.
"""
from __future__ import annotations

import mujoco
import numpy as np

from robots import gl


class CameraError(ValueError):
    """A camera name the model does not have."""


class RGBDCameras:
    """Offscreen RGB-D rendering of a model's named cameras at `size` x `size` pixels.

    rgbd(name) -> rgb uint8 (size, size, 3), depth float32 (size, size) in metres, clipped to
    `max_depth` (empty space reads max_depth); point_cloud(name) -> (n, 6) world xyz + rgb in [0, 1].
    """

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData, size: int = 128, max_depth: float = 10.0):
        if size <= 0:
            raise CameraError(f"image size must be positive, got {size}")
        self._model, self._data, self._size, self.max_depth = model, data, int(size), float(max_depth)
        self._camera_ids: dict[str, int] = {}
        self._context = None
        self._rgb = np.empty((size, size, 3), dtype=np.uint8)
        self._depth = np.empty((size, size), dtype=np.float32)

    def camera_id(self, name: str) -> int:
        camera = self._camera_ids.get(name)
        if camera is None:
            camera = mujoco.mj_name2id(self._model, mujoco.mjtObj.mjOBJ_CAMERA, name)
            if camera < 0:
                names = [mujoco.mj_id2name(self._model, mujoco.mjtObj.mjOBJ_CAMERA, i) for i in range(self._model.ncam)]
                raise CameraError(f"no camera named {name!r}; the model has {names}")
            self._camera_ids[name] = camera
        return camera

    def _open(self) -> None:
        size = self._size
        self._gl = gl.gl_context(size, size)
        self._context = mujoco.MjrContext(self._model, mujoco.mjtFontScale.mjFONTSCALE_100)
        mujoco.mjr_setBuffer(mujoco.mjtFramebuffer.mjFB_OFFSCREEN, self._context)
        self._context.readDepthMap = mujoco.mjtDepthMap.mjDEPTH_ZEROFAR     # reversed Z: far reads 0
        if self._context.offWidth < size or self._context.offHeight < size:
            raise CameraError(f"offscreen buffer {self._context.offWidth}x{self._context.offHeight} is smaller than "
                              f"the image size {size}; raise visual.global.offwidth/offheight")
        self._scene = mujoco.MjvScene(self._model, maxgeom=max(1000, 2 * self._model.ngeom))
        self._scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = False
        self._scene.flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = False
        self._option = mujoco.MjvOption()
        self._option.sitegroup[:] = 0                  # sites are markers (the ee point), not seen by a camera
        self._camera = mujoco.MjvCamera()
        self._camera.type = mujoco.mjtCamera.mjCAMERA_FIXED
        self._rect = mujoco.MjrRect(0, 0, size, size)
        extent = self._model.stat.extent
        near, far = np.float32(self._model.vis.map.znear * extent), np.float32(self._model.vis.map.zfar * extent)
        # Reversed-Z projection, undone as mujoco.Renderer does: depth = d / (z_buffer + c).
        self._depth_c = float(np.float32(-0.5) * (-(far + near) / (far - near)) - np.float32(0.5))
        self._depth_d = float(np.float32(-0.5) * (-(np.float32(2) * far * near) / (far - near)))
        self._gl_rgb = np.empty((size, size, 3), dtype=np.uint8)
        self._gl_depth = np.empty((size, size), dtype=np.float32)

    def rgbd(self, name: str) -> tuple[np.ndarray, np.ndarray]:
        """Render camera `name`: (rgb uint8 (s, s, 3), depth float32 (s, s) metres, clipped to max_depth)."""
        camera = self.camera_id(name)
        if self._context is None:
            self._open()
        self._gl.make_current()
        self._camera.fixedcamid = camera
        mujoco.mjv_updateScene(self._model, self._data, self._option, None, self._camera,
                               mujoco.mjtCatBit.mjCAT_ALL.value, self._scene)
        mujoco.mjr_render(self._rect, self._scene, self._context)
        mujoco.mjr_readPixels(self._gl_rgb, self._gl_depth, self._rect, self._context)
        rgb = self._gl_rgb[::-1].copy()                   # OpenGL rows run bottom-up
        depth = self._depth_d / (self._gl_depth[::-1].astype(np.float64) + self._depth_c)
        return rgb, np.minimum(depth, self.max_depth).astype(np.float32)

    def rays(self, name: str) -> np.ndarray:
        """Per pixel, the camera-frame point at unit depth, (s, s, 3); the camera looks along -z."""
        fovy = np.deg2rad(self._model.cam_fovy[self.camera_id(name)])
        focal = 0.5 * self._size / np.tan(0.5 * fovy)
        centres = np.arange(self._size) + 0.5 - 0.5 * self._size
        x = np.broadcast_to(centres[None, :] / focal, (self._size, self._size))
        y = np.broadcast_to(-centres[:, None] / focal, (self._size, self._size))
        return np.stack([x, y, -np.ones_like(x)], axis=-1)

    def point_cloud(self, name: str) -> np.ndarray:
        """World-frame coloured points of camera `name`, (n, 6): xyz and rgb in [0, 1]; far pixels dropped."""
        rgb, depth = self.rgbd(name)
        valid = depth < self.max_depth
        local = self.rays(name)[valid] * depth[valid][:, None]
        camera = self.camera_id(name)
        world = self._data.cam_xpos[camera] + local @ self._data.cam_xmat[camera].reshape(3, 3).T
        return np.hstack([world, rgb[valid].astype(float) / 255.0])

    def close(self) -> None:
        if self._context is not None:
            self._context.free()
            self._context = None
            self._gl.free()
