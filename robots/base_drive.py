"""Wheel odometry of the differential-drive base, from its actual planar motion.

The base is driven as a unicycle (forward speed V, yaw rate omega); the wheels of a real Fetch
would turn by dphi_R = (ds + (l/2) dtheta) / r and dphi_L = (ds - (l/2) dtheta) / r for a
displacement ds along the arc and a heading change dtheta (r: wheel radius, l: separation), which
is the inverse of DESIGN.md's V = r (dphi_R + dphi_L) / (2 dt), omega = r (dphi_R - dphi_L) / (l dt)
(that forward conversion is written once, models.binding.unicycle).
"""
from __future__ import annotations

import math

from fg_engine.angles import wrap
from robots.fetch_urdf import WHEEL_RADIUS, WHEEL_SEPARATION


def wheel_increments(x0: float, y0: float, yaw0: float, x1: float, y1: float, yaw1: float,
                     radius: float = WHEEL_RADIUS, separation: float = WHEEL_SEPARATION) -> tuple[float, float]:
    """(dphi_R, dphi_L) in radians that roll the base from pose 0 to pose 1 along a circular arc.

    The chord of an arc points along the mid heading; its length is 2 R sin(dtheta / 2), so the
    arc length is the chord scaled by (dtheta / 2) / sin(dtheta / 2).
    """
    dtheta = float(wrap(yaw1 - yaw0))
    mid = yaw0 + 0.5 * dtheta
    chord_forward = (x1 - x0) * math.cos(mid) + (y1 - y0) * math.sin(mid)
    half = 0.5 * dtheta
    arc = chord_forward * (half / math.sin(half) if abs(half) > 1e-9 else 1.0)
    turn = 0.5 * separation * dtheta
    return (arc + turn) / radius, (arc - turn) / radius
