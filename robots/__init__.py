"""MuJoCo robots and the adapters that fill the ports `models` defines.

Importing this package first chooses MuJoCo's offscreen GL backend (EGL, else OSMesa; see
robots.gl), which must happen before mujoco is imported anywhere.
"""
from robots import gl as _gl

_gl.choose_backend()
