"""Tables, the TV stand, the sofa and the chair: static box assemblies with one receptacle each."""
from __future__ import annotations

import mujoco

from tasks.furniture.parts import FurnitureError, Receptacle, box_between, receptacle_site

TABLE_HEIGHT = 0.75


def _check(name: str, width: float, depth: float) -> None:
    if width <= 0.3 or depth <= 0.3:
        raise FurnitureError(f"{name}: width and depth must exceed 0.3 m, got {width} x {depth}")


def add_table(parent: mujoco.MjsBody, name: str, width: float, depth: float, pos, yaw_quat):
    """A four-legged table, top at 0.75 m; returns (receptacles, body name)."""
    _check(name, width, depth)
    body = parent.add_body(name=name, pos=[pos[0], pos[1], 0.0], quat=yaw_quat)
    hw, hd, top = width / 2, depth / 2, TABLE_HEIGHT
    box_between(body, (-hw, -hd, top - 0.04), (hw, hd, top), "light_wood")
    for sx in (-1, 1):
        for sy in (-1, 1):
            x, y = sx * (hw - 0.06), sy * (hd - 0.06)
            box_between(body, (x - 0.03, y - 0.03, 0.0), (x + 0.03, y + 0.03, top - 0.04), "wood")
    receptacle = Receptacle(name=name, kind="open", furniture=name)
    receptacle_site(body, name, (0.0, 0.0), (hw - 0.04, hd - 0.04), top, 0.6)
    return [receptacle], name


def add_tv_stand(parent: mujoco.MjsBody, width: float, pos, yaw_quat):
    """A low cabinet with a TV at its back; objects go on the free strip in front of the TV."""
    depth, top = 0.46, 0.52
    _check("tv_stand", width, depth)
    body = parent.add_body(name="tv_stand", pos=[pos[0], pos[1], 0.0], quat=yaw_quat)
    hw, hd = width / 2, depth / 2
    box_between(body, (-hw, -hd, 0.0), (hw, hd, top), "wood")
    box_between(body, (-0.55, -hd + 0.04, top), (0.55, -hd + 0.1, top + 0.05), "dark")        # TV foot
    box_between(body, (-0.6, -hd + 0.05, top + 0.05), (0.6, -hd + 0.09, top + 0.75), "dark")  # TV panel
    receptacle = Receptacle(name="tv_stand", kind="open", furniture="tv_stand")
    front_strip = (-hd + 0.14, hd - 0.04)
    receptacle_site(body, "tv_stand", (0.0, sum(front_strip) / 2), (hw - 0.05, (front_strip[1] - front_strip[0]) / 2),
                    top, 0.6)
    return [receptacle], "tv_stand"


def add_sofa(parent: mujoco.MjsBody, width: float, pos, yaw_quat):
    """A sofa: base, seat cushion, back and arms; objects rest on the seat."""
    depth, seat = 0.90, 0.45
    _check("sofa", width, depth)
    body = parent.add_body(name="sofa", pos=[pos[0], pos[1], 0.0], quat=yaw_quat)
    hw, hd, arm = width / 2, depth / 2, 0.16
    box_between(body, (-hw, -hd, 0.0), (hw, hd, seat - 0.12), "fabric")
    box_between(body, (-hw + arm, -hd + 0.22, seat - 0.12), (hw - arm, hd, seat), "cushion")
    box_between(body, (-hw, -hd, seat - 0.12), (hw, -hd + 0.22, 0.88), "fabric")
    for side in (-1, 1):
        x_out, x_in = side * hw, side * (hw - arm)
        box_between(body, (min(x_out, x_in), -hd + 0.22, seat - 0.12), (max(x_out, x_in), hd, 0.62), "fabric")
    receptacle = Receptacle(name="sofa", kind="open", furniture="sofa")
    receptacle_site(body, "sofa", (0.0, (-hd + 0.22 + hd) / 2), (hw - arm - 0.04, (hd - (-hd + 0.22)) / 2 - 0.04),
                    seat, 0.5)
    return [receptacle], "sofa"


def add_chair(parent: mujoco.MjsBody, pos, yaw_quat):
    """A chair with a back; objects rest on the seat."""
    width, depth, seat = 0.48, 0.48, 0.46
    body = parent.add_body(name="chair", pos=[pos[0], pos[1], 0.0], quat=yaw_quat)
    hw, hd = width / 2, depth / 2
    box_between(body, (-hw, -hd, seat - 0.04), (hw, hd, seat), "wood")
    box_between(body, (-hw, -hd, seat), (hw, -hd + 0.04, 0.92), "wood")
    for sx in (-1, 1):
        for sy in (-1, 1):
            x, y = sx * (hw - 0.03), sy * (hd - 0.03)
            box_between(body, (x - 0.02, y - 0.02, 0.0), (x + 0.02, y + 0.02, seat - 0.04), "wood")
    receptacle = Receptacle(name="chair", kind="open", furniture="chair")
    receptacle_site(body, "chair", (0.0, 0.02), (hw - 0.04, hd - 0.08), seat, 0.45)
    return [receptacle], "chair"
