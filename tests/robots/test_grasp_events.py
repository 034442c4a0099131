"""The controller's "grasp failed" event on the simulated Fetch: the robot's `is_holding` reading
reaches the controller level through robots.graph_binding's observation port, and a grasp
command with no object within the magic grasp's 0.15 m of the end-effector yields exactly one
"grasp failed" event, while one with the object within reach yields none (and the robot holds it).
The distances are measured on MuJoCo's own state at the tick of the command."""
from __future__ import annotations

import numpy as np
import pytest

from models.haif.events import add_grasp_failed, holding_port
from robot_scenes import add_box, build, rest_ee_position
from robots.graph_binding import ObservationBinding, SensorPort
from robots.grasp import GRASP_RADIUS
from robots.haif import whole_body_controller

HALF = 0.03                      # cube half size
GRASP_TICK, FAILED_AFTER, TICKS = 10, 4, 20


def cube_on_pedestal(offset):
    """A free cube at the rest ee point + offset, resting on a static pillar from the floor."""
    centre = rest_ee_position() + np.asarray(offset, float)

    def scene(spec):
        add_box(spec, "obj_0", centre, (HALF, HALF, HALF), free=True)
        top = centre[2] - HALF
        add_box(spec, "pedestal", (centre[0], centre[1], top / 2), (HALF, HALF, top / 2), rgba=(0.5, 0.5, 0.5, 1))
    return scene


@pytest.mark.parametrize("distance, fails", [(0.10, False), (0.25, True)], ids=["within_reach", "out_of_reach"])
def test_grasp_failed_event_from_the_holding_flag(distance, fails):
    model, data, robot = build(cube_on_pedestal([0.0, distance, 0.0]), graspable=("obj_0",))
    controller = whole_body_controller(robot)
    controller.set_joint_goal(robot.observe()["joint"])                 # the arm holds where it is
    add_grasp_failed(controller, "grasp_failed", ticks=FAILED_AFTER)
    binding = ObservationBinding(controller.graph, [SensorPort("is_holding", holding_port(controller))])
    failed, gap = [], None
    for tick in range(TICKS):
        obs = robot.observe()
        binding.feed(obs)
        if tick == GRASP_TICK:
            gap = float(np.linalg.norm(data.body("obj_0").xipos - obs["ee_pos"]))
        gripper = controller.gripper.command(1.0 if tick == GRASP_TICK else 0.0)
        forward, turn, arm = controller.step(obs["joint"], obs["joint_vel"], obs["wheel_pos"], obs["base_pose"])
        failed += [(tick, event.observation) for event in controller.events if event.modality == "grasp_failed"]
        robot.step(np.concatenate([[forward, turn], arm, [gripper]]))
    assert (gap > GRASP_RADIUS) is fails                                # the scene is what the case claims
    assert (robot.held is None) is fails
    # counting the tick of the command, the FAILED_AFTER-th tick with the hand still empty
    assert failed == ([(GRASP_TICK + FAILED_AFTER - 1, 1)] if fails else [])
