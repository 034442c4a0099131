"""An episode's scene: the apartment spec with the episode's objects (the robot is added by the
caller, e.g. robots.fetch.add_fetch), its initial state, and the names the robot's magic grasp
registers: the objects (free bodies) and the handles (sites `handle_<link>`)."""
from __future__ import annotations

import mujoco

from tasks.apartment.build import Apartment, build_apartment
from tasks.apartment.catalog import layout
from tasks.context import set_articulation
from tasks.episode import Episode
from tasks.ycb import add_object, kind


def scene_apartment(episode: Episode) -> Apartment:
    """A fresh apartment spec of the episode's layout holding its objects at their start poses."""
    apartment = build_apartment(layout(episode.macro, episode.micro))
    for spec in episode.objects:
        add_object(apartment.spec.worldbody, spec.name, kind(spec.kind), spec.pos, spec.yaw)
    return apartment


def initial_state(model: mujoco.MjModel, data: mujoco.MjData, episode: Episode) -> None:
    """Reset data to the episode's start (objects as compiled, drawers and door as the task says)."""
    mujoco.mj_resetData(model, data)
    set_articulation(model, data, episode.articulation)
    mujoco.mj_kinematics(model, data)


def graspable_names(episode: Episode) -> list[str]:
    """Bodies the magic grasp may attach: every object of the episode (free bodies)."""
    return [spec.name for spec in episode.objects]


def handle_names(apartment: Apartment) -> list[str]:
    """Handle sites (`handle_<link>`) of every drawer and of the fridge door."""
    return [articulation.handle for articulation in apartment.articulations]
