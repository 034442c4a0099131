"""Colours and offscreen-rendering options shared by every scene part."""
from __future__ import annotations

import mujoco

RGBA = {
    "floor": (0.78, 0.74, 0.68, 1.0),
    "wall": (0.92, 0.92, 0.90, 1.0),
    "wood": (0.55, 0.38, 0.22, 1.0),
    "light_wood": (0.76, 0.60, 0.42, 1.0),
    "counter_top": (0.35, 0.35, 0.38, 1.0),
    "cabinet": (0.85, 0.83, 0.78, 1.0),
    "drawer": (0.70, 0.66, 0.60, 1.0),
    "metal": (0.60, 0.62, 0.65, 1.0),
    "fridge": (0.88, 0.90, 0.92, 1.0),
    "fridge_inside": (0.80, 0.86, 0.90, 1.0),
    "fabric": (0.30, 0.42, 0.55, 1.0),
    "cushion": (0.40, 0.52, 0.66, 1.0),
    "dark": (0.15, 0.15, 0.17, 1.0),
    "sink": (0.70, 0.72, 0.75, 1.0),
}


def configure_fast_rendering(spec: mujoco.MjSpec) -> None:
    """Visual options for cheap offscreen CPU rendering at 128 x 128: no shadows, no reflections,
    a modest offscreen buffer, a headlight plus two directional lights without shadows."""
    spec.visual.quality.shadowsize = 0
    spec.visual.quality.offsamples = 0
    spec.visual.global_.offwidth = 640
    spec.visual.global_.offheight = 480
    spec.visual.headlight.ambient = [0.35, 0.35, 0.35]
    spec.visual.headlight.diffuse = [0.45, 0.45, 0.45]
    spec.visual.headlight.specular = [0.0, 0.0, 0.0]
    spec.visual.map.zfar = 60.0
    for direction in ((0.3, 0.2, -1.0), (-0.3, -0.4, -1.0)):
        light = spec.worldbody.add_light()
        light.type = mujoco.mjtLightType.mjLIGHT_DIRECTIONAL
        light.dir = direction
        light.pos = (0.0, 0.0, 4.0)
        light.castshadow = False
        light.diffuse = (0.35, 0.35, 0.35)
        light.specular = (0.0, 0.0, 0.0)
