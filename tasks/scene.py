"""An episode's scene: the apartment spec with the episode's objects, its initial state, the names
the robot's magic grasp registers (the objects, free bodies, and the handles, sites
`handle_<link>`), and the whole scene with the Fetch in it.

The compiled scene sleeps (MuJoCo's `mjENBL_SLEEP`): a kinematic tree (an object, a drawer, the
fridge door) whose speed stays under `model.opt.sleep_tolerance` for 10 substeps is taken out of
collision and integration until something touches it, an active equality (the grasp weld) ties it
to an awake tree, or its pose is set (a teleport). Objects at rest are most of the ~100 contacts
of an apartment scene, so this is most of `env.step`'s cost. The robot never sleeps.
"""
from __future__ import annotations

import mujoco

from tasks.apartment.build import Apartment, build_apartment
from tasks.apartment.catalog import layout
from tasks.context import set_articulation
from tasks.episode_spec import Episode
from tasks.ycb import add_object, kind

ROBOT_ROOT = "base_link"          # the Fetch's root body (robots.fetch.add_fetch)


def compile_with_fetch(episode: Episode) -> tuple[mujoco.MjModel, mujoco.MjData, tuple[str, ...]]:
    """The episode's scene with the Fetch added, compiled: (model, data, handle site names)."""
    from robots.fetch import add_fetch

    apartment = scene_apartment(episode)
    add_fetch(apartment.spec)
    enable_sleeping(apartment.spec)
    model = apartment.spec.compile()
    return model, mujoco.MjData(model), tuple(handle_names(apartment))


def enable_sleeping(spec: mujoco.MjSpec) -> None:
    """Let bodies at rest sleep; the Fetch (the tree under ROBOT_ROOT) never does, whatever it does."""
    spec.option.enableflags |= int(mujoco.mjtEnableBit.mjENBL_SLEEP)
    spec.body(ROBOT_ROOT).sleep = mujoco.mjtSleepPolicy.mjSLEEP_NEVER


def forward_awake(model: mujoco.MjModel, data: mujoco.MjData) -> None:
    """mj_forward with every tree woken first, so data.contact holds every contact of the scene
    (a sleeping tree's contacts with the static world are not computed while it sleeps). The trees
    fall asleep again after 10 still substeps."""
    flags = model.opt.enableflags
    model.opt.enableflags = flags & ~int(mujoco.mjtEnableBit.mjENBL_SLEEP)     # wakes all trees
    try:
        mujoco.mj_forward(model, data)
    finally:
        model.opt.enableflags = flags


def episode_with_robot(episode: Episode, **robot_options):
    """The episode's scene with the Fetch, compiled and at its initial state.

    Returns (model, data, robot): a `robots.robot.FetchRobot` with the episode's objects and
    handles registered, the arm at rest, the base where the compiled model puts it.
    robot_options: passed on to FetchRobot (e.g. image_size).
    """
    from robots.fetch import ARM_REST
    from robots.robot import FetchRobot

    model, data, handles = compile_with_fetch(episode)
    initial_state(model, data, episode)
    robot = FetchRobot(model, data, graspable=graspable_names(episode), handles=handles, **robot_options)
    robot.set_arm(ARM_REST)
    return model, data, robot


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
