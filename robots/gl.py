"""Choose MuJoCo's offscreen GL backend before mujoco is first imported.

MuJoCo reads MUJOCO_GL once, at import. `choose_backend()` (run by `robots/__init__.py`) keeps a
value the user set, else probes EGL (headless, default) and then OSMesa with ctypes, without
importing mujoco, and sets MUJOCO_GL (and PyOpenGL's PYOPENGL_PLATFORM) accordingly. If mujoco
was imported first, MUJOCO_GL is left alone and `gl_context` still opens the probed backend
directly. When neither works, MUJOCO_GL is set to "disable" so physics still runs, and any render
raises RenderBackendError naming both backends and why each failed. A backend the user chose
(MUJOCO_GL=egl or osmesa) is probed before its context is made, and a context that fails to open
is a RenderBackendError too, naming both backends (never PyOpenGL's NullFunctionError).
"""
from __future__ import annotations

import ctypes
import ctypes.util
import importlib
import os
import sys

_EGL_PLATFORM_DEVICE_EXT = 0x313F


class RenderBackendError(RuntimeError):
    """No offscreen OpenGL backend (EGL or OSMesa) is usable."""


BACKEND: str | None = None           # "egl", "osmesa", a user-set value, or "disable"
PROBE_ERRORS: dict[str, str] = {}
_WORKING: set[str] = set()           # backends a probe found usable (probed once per process)


def _egl_works() -> str | None:
    """None if an EGL display initialises (device platform first, then the default display), else why not."""
    try:
        egl = ctypes.CDLL("libEGL.so.1")
    except OSError as err:
        return f"libEGL.so.1 not loadable ({err})"
    egl.eglGetProcAddress.restype = ctypes.c_void_p
    egl.eglGetProcAddress.argtypes = [ctypes.c_char_p]
    egl.eglGetDisplay.restype = ctypes.c_void_p
    egl.eglGetDisplay.argtypes = [ctypes.c_void_p]
    egl.eglInitialize.argtypes = [ctypes.c_void_p, ctypes.POINTER(ctypes.c_int), ctypes.POINTER(ctypes.c_int)]
    egl.eglTerminate.argtypes = [ctypes.c_void_p]
    displays = []
    query_address = egl.eglGetProcAddress(b"eglQueryDevicesEXT")
    platform_address = egl.eglGetProcAddress(b"eglGetPlatformDisplayEXT")
    if query_address and platform_address:
        query = ctypes.CFUNCTYPE(ctypes.c_uint, ctypes.c_int, ctypes.POINTER(ctypes.c_void_p),
                                 ctypes.POINTER(ctypes.c_int))(query_address)
        get_platform_display = ctypes.CFUNCTYPE(ctypes.c_void_p, ctypes.c_uint, ctypes.c_void_p,
                                                ctypes.c_void_p)(platform_address)
        devices, count = (ctypes.c_void_p * 8)(), ctypes.c_int(0)
        if query(8, devices, ctypes.byref(count)):
            displays += [get_platform_display(_EGL_PLATFORM_DEVICE_EXT, devices[i], None) for i in range(count.value)]
    displays.append(egl.eglGetDisplay(None))
    for display in displays:
        major, minor = ctypes.c_int(0), ctypes.c_int(0)
        if display and egl.eglInitialize(display, ctypes.byref(major), ctypes.byref(minor)):
            egl.eglTerminate(display)
            return None
    return "no EGL display could be initialised"


def _osmesa_works() -> str | None:
    """None if libOSMesa loads and exports OSMesaCreateContextExt, else why not."""
    name = ctypes.util.find_library("OSMesa") or "libOSMesa.so.8"
    try:
        osmesa = ctypes.CDLL(name)
    except OSError as err:
        return f"{name} not loadable ({err}); install it with `apt-get install libosmesa6`"
    return None if hasattr(osmesa, "OSMesaCreateContextExt") else f"{name} lacks OSMesaCreateContextExt"


def choose_backend(environ=os.environ, modules=sys.modules) -> str:
    """Decide the backend (see module docstring); returns it (decided once per process)."""
    global BACKEND
    if BACKEND is not None:
        return BACKEND
    chosen = environ.get("MUJOCO_GL", "").strip().lower()
    if chosen:
        BACKEND = chosen                       # the user's choice
        return BACKEND
    too_late = "mujoco" in modules             # mujoco read MUJOCO_GL already; gl_context still uses ours
    for backend, probe in (("egl", _egl_works), ("osmesa", _osmesa_works)):
        reason = probe()
        if reason is None:
            if not too_late:
                environ["MUJOCO_GL"] = backend
            environ.setdefault("PYOPENGL_PLATFORM", backend)
            BACKEND = backend
            _WORKING.add(backend)
            return backend
        PROBE_ERRORS[backend] = reason
    if not too_late:
        environ["MUJOCO_GL"] = "disable"
    BACKEND = "disable"
    return BACKEND


def require_rendering() -> None:
    """Raise RenderBackendError when the probe found neither EGL nor OSMesa usable."""
    if BACKEND == "disable":
        details = "; ".join(f"{name}: {why}" for name, why in PROBE_ERRORS.items()) or "MUJOCO_GL=disable was set"
        raise RenderBackendError(f"offscreen rendering needs EGL or OSMesa and neither works ({details}); "
                                 "install libegl1 (EGL) or libosmesa6 (OSMesa), or set MUJOCO_GL")


_PROBES = {"egl": _egl_works, "osmesa": _osmesa_works}


def _both_backends(failed: str, why: str) -> RenderBackendError:
    """The error for backend `failed` (why: its reason), with what the other backend says."""
    parts = [f"{failed}: {why}"]
    for name, probe in _PROBES.items():
        if name != failed:
            reason = PROBE_ERRORS.get(name) or probe()
            parts.append(f"{name}: {reason}" if reason else f"{name}: works here (set MUJOCO_GL={name})")
    return RenderBackendError(f"offscreen rendering with MUJOCO_GL={failed} failed ({'; '.join(parts)}); "
                              "install libegl1 (EGL) or libosmesa6 (OSMesa), or set MUJOCO_GL")


def gl_context(width: int, height: int):
    """An offscreen GL context of the chosen backend, made current. EGL and OSMesa contexts come from
    mujoco.egl / mujoco.osmesa directly, so they work even when mujoco was imported before robots
    (and took its own default); any other user-set MUJOCO_GL uses mujoco.GLContext."""
    require_rendering()
    if BACKEND in _PROBES and BACKEND not in _WORKING:
        reason = PROBE_ERRORS.get(BACKEND) or _PROBES[BACKEND]()
        if reason:                               # a user's choice that cannot work: say so before PyOpenGL does
            raise _both_backends(BACKEND, reason)
        _WORKING.add(BACKEND)
        context_class = importlib.import_module(f"mujoco.{BACKEND}").GLContext
    else:
        context_class = importlib.import_module("mujoco").GLContext
    try:
        context = context_class(width, height)
        context.make_current()
    except Exception as error:                   # e.g. PyOpenGL's NullFunctionError
        first = (str(error).strip().splitlines() or [""])[0]
        raise _both_backends(str(BACKEND), f"{type(error).__name__}: {first}") from None
    return context
