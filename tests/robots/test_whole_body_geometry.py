"""The Fetch's numbers for the controller from the URDF table alone equal what is read off the
compiled MuJoCo robot: the arm chain (FetchRobot.arm_chain, robots.chain's extraction) and the
base geometry, for a base away from the origin."""
from __future__ import annotations

import numpy as np

from robot_scenes import build
from robots.haif import base_geometry, fetch_chain, fetch_geometry


def test_table_chain_and_geometry_equal_the_mujoco_ones():
    _, _, robot = build()
    robot.set_base_pose(0.4, -0.3, 0.7)
    extracted, table = robot.arm_chain(), fetch_chain((0.4, -0.3, 0.7))
    assert extracted.names == table.names
    for field in ("offset_pos", "offset_quat", "axis", "lower", "upper", "max_velocity", "ee_pos", "ee_quat",
                  "root_pos", "root_quat"):
        np.testing.assert_allclose(getattr(table, field), getattr(extracted, field), rtol=0, atol=1e-12, err_msg=field)
    read, from_table = base_geometry(robot), fetch_geometry()
    assert (read.wheel_radius, read.wheel_separation) == (from_table.wheel_radius, from_table.wheel_separation)
    np.testing.assert_allclose(from_table.root_offset_pos, read.root_offset_pos, rtol=0, atol=1e-12)
    np.testing.assert_allclose(from_table.root_offset_quat, read.root_offset_quat, rtol=0, atol=1e-12)
