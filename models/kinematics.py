"""A serial hinge chain as plain numpy data, and the one forward kinematics over it.

`robots` extracts a `KinematicChain` from any MuJoCo model; the continuous controller builds its
generative model from it. Conventions (quaternions w-x-y-z):

- joint j's frame sits at `offset_pos[j]`, rotated by `offset_quat[j]`, in joint j-1's frame
  (joint -1 is the root body); the joint then rotates by its angle about `axis[j]` (a unit vector
  in its own frame). The rotated frame is "link j".
- the end-effector point is at `ee_pos`, rotated by `ee_quat`, in the last link's frame.
- `root_pos`, `root_quat`: the root body's world pose when the chain was extracted.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from models import quaternion as quat


class ChainError(ValueError):
    """A kinematic chain that is malformed or cannot be built; the message names the joint."""


@dataclass(frozen=True, eq=False)
class KinematicChain:
    """n hinge joints from a root body to an end-effector point.

    Shapes: names (n,), offset_pos (n, 3), offset_quat (n, 4), axis (n, 3), lower / upper /
    max_velocity (n,) (+-inf when unlimited or unknown), ee_pos (3,), ee_quat (4,),
    root_pos (3,), root_quat (4,).
    """

    names: tuple[str, ...]
    offset_pos: np.ndarray
    offset_quat: np.ndarray
    axis: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    max_velocity: np.ndarray
    ee_pos: np.ndarray
    ee_quat: np.ndarray
    root_pos: np.ndarray
    root_quat: np.ndarray

    def __post_init__(self) -> None:
        n = len(self.names)
        if n == 0:
            raise ChainError("a kinematic chain needs at least one joint")
        expected = {
            "offset_pos": (n, 3), "offset_quat": (n, 4), "axis": (n, 3), "lower": (n,),
            "upper": (n,), "max_velocity": (n,), "ee_pos": (3,), "ee_quat": (4,),
            "root_pos": (3,), "root_quat": (4,),
        }
        for field_name, shape in expected.items():
            value = np.asarray(getattr(self, field_name), dtype=float)
            if value.shape != shape:
                raise ChainError(f"KinematicChain.{field_name} has shape {value.shape}, expected {shape}")
            if np.isnan(value).any():
                raise ChainError(f"KinematicChain.{field_name} contains NaN")
            value.setflags(write=False)
            object.__setattr__(self, field_name, value)
        norms = np.linalg.norm(self.axis, axis=1)
        for name, norm in zip(self.names, norms):
            if not np.isclose(norm, 1.0, atol=1e-6):
                raise ChainError(f"joint {name!r}: axis has norm {norm:.6g}, expected a unit vector")
        for name, lo, hi in zip(self.names, self.lower, self.upper):
            if lo > hi:
                raise ChainError(f"joint {name!r}: lower limit {lo} above upper limit {hi}")
        object.__setattr__(self, "names", tuple(self.names))

    @property
    def n_joints(self) -> int:
        return len(self.names)

    def link_rotations(self, angles: np.ndarray) -> np.ndarray:
        """Per-joint local rotation offset_quat[j] * q_axis(angle[j]), (n,) -> (n, 4)."""
        angles = np.asarray(angles, dtype=float)
        if angles.shape != (self.n_joints,):
            raise ChainError(f"expected {self.n_joints} joint angles, got shape {angles.shape}")
        return joint_rotation(self.offset_quat, self.axis, angles)


def joint_rotation(offset_quat: np.ndarray, axis: np.ndarray, angle: np.ndarray | float) -> np.ndarray:
    """A hinge's local rotation offset_quat * q_axis(angle): shapes (..., 4), (..., 3), (...) -> (..., 4)."""
    return quat.multiply(offset_quat, quat.from_axis_angle(axis, angle))


def compose(position: np.ndarray, orientation: np.ndarray, offset_pos: np.ndarray, offset_quat: np.ndarray
            ) -> tuple[np.ndarray, np.ndarray]:
    """The world pose of a frame at (offset_pos (..., 3), offset_quat (..., 4)) in the frame at
    (position (..., 3), orientation (..., 4)): (position + rotate(orientation, offset_pos),
    orientation * offset_quat). The one rigid-transform product of the chain (link by link here,
    in the controller's g_e and in the chain extractor)."""
    return position + quat.rotate(orientation, offset_pos), quat.multiply(orientation, offset_quat)


def forward_kinematics(chain: KinematicChain, angles: np.ndarray,
                       root_pos: np.ndarray | None = None, root_quat: np.ndarray | None = None
                       ) -> tuple[np.ndarray, np.ndarray]:
    """World poses of every link frame and of the end-effector point.

    Returns positions (n + 1, 3) and quaternions (n + 1, 4): rows 0..n-1 are the link frames
    (joint origins, after their rotation), row n is the end-effector point. The root pose
    defaults to the one recorded at extraction.
    """
    position = np.asarray(chain.root_pos if root_pos is None else root_pos, dtype=float)
    orientation = np.asarray(chain.root_quat if root_quat is None else root_quat, dtype=float)
    local = chain.link_rotations(angles)
    positions, orientations = [], []
    for j in range(chain.n_joints):
        position, orientation = compose(position, orientation, chain.offset_pos[j], local[j])
        positions.append(position)
        orientations.append(orientation)
    position, orientation = compose(position, orientation, chain.ee_pos, chain.ee_quat)
    positions.append(position)
    orientations.append(orientation)
    return np.array(positions), np.array(orientations)
