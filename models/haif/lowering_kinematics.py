"""Lowerings of the kinematic factor kinds into the fused Gauss-Newton system.

- `PoseLowering`: PoseFactor over OffsetJoint or FixedOffset (g_e of a hinge, the ee offset),
  kernel models.haif.compiled_kernels.pose_terms.
- `DriveLowering`: BasePoseFactor over DiffDrive (the base pose from the wheels) and PoseFactor
  over Composite(BaseToRoot, DiffDrive) (the arm root through the base), kernel
  models.haif.compiled_base_kernels.drive_terms.
Array parameters (offsets, axes, precisions, input weights) are bound as views of the packed rows
(fg_engine.continuous.bound_parameters); a factor whose precision became a full matrix is
linearised by itself for as long as it stays so (fused_flow.place_linearization).
"""
from __future__ import annotations

from operator import attrgetter, is_

import numpy as np

from fg_engine.continuous.bound_parameters import BoundParameters, require
from fg_engine.replacements import replacements
from fg_engine.fast_call import FastCall
from fg_engine.continuous.fused_flow import GaussNewtonLowering, TermGroup, place_linearization
from models.haif.base import BaseToRoot, DiffDrive
from models.haif.compiled_base_kernels import drive_terms
from models.haif.compiled_kernels import POSE_HI, POSE_LO, pose_terms
from models.haif.kinematic_functions import OffsetJoint

_PRECISION, _FUNCTION = attrgetter("precision"), attrgetter("function")


def _block(slot: int, dim: int) -> list[int]:
    return [slot + i if slot >= 0 else -1 for i in range(dim)]


def _plain(factor) -> bool:
    """Output belief on row 0, inputs on row 0 (what the kernels index)."""
    return factor.output is not None and factor.output_row == 0 and not any(factor.input_rows)


class _PackedGroup(TermGroup):
    """Shared by the kinematic groups: bound parameters, precision objects, Python fallbacks."""

    def __init__(self, layout) -> None:
        super().__init__(layout)
        self.bound = BoundParameters()
        self.precision_index: list[int] = []          # per factor: its precision values' bound index
        self.precisions: list = []
        self.functions: list = []                     # per factor: the function it was packed with
        self.slots = None
        self.all_enabled = True
        self.seen = -1                                # replacements() at the last check (-1: none yet)
        self.pose_terms, self.drive_terms = FastCall(pose_terms), FastCall(drive_terms)

    def bind_precision(self, factor, view: np.ndarray) -> None:
        require(factor, "precision", "function")
        self.functions.append(factor.function)
        self.precisions.append(factor.precision)
        self.precision_index.append(self.bound.bind(factor.precision, "value", view))

    def refresh_bound(self, enabled: np.ndarray) -> None:
        """Follow replaced precisions and parameters; disable (fall back for) what does not fit."""
        if replacements() == self.seen:
            return                                    # nothing replaced anywhere since the last tick
        self.seen = replacements()
        if all(map(is_, map(_PRECISION, self.factors), self.precisions)) and not self.bound.stale() \
                and all(map(is_, map(_FUNCTION, self.factors), self.functions)):
            return                                    # replacements elsewhere: none of this group's
        unfit = self.bound.follow(self.precisions, list(map(_PRECISION, self.factors)), self.precision_index)
        # a precision that is a full matrix now, or a parameter of another size: that factor
        # linearises itself (until it fits again)
        for k, (factor, precision) in enumerate(zip(self.factors, self.precisions)):
            # a replaced function (another kind, maybe): that factor linearises itself from now on
            enabled[k] = precision.diagonal and precision.value is self.bound.views[self.precision_index[k]] \
                and factor.function is self.functions[k] \
                and not ({id(factor), id(factor.function), id(getattr(factor.function, "outer", None))} & unfit)
        self.all_enabled = bool(enabled.all())
        self.fallbacks = ~enabled
        self.seen = replacements()                    # after the re-binds, which count too

    def switched(self):
        """Per factor, its dense block: written while the factor linearises itself (a full precision
        matrix fills what the kernels' sparse blocks leave out)."""
        return self.dense

    def switches(self):
        return self.fallbacks

    def fallback(self, H, g, enabled) -> None:
        if self.all_enabled:
            return
        for k in np.flatnonzero(~enabled):
            place_linearization(H, g, self.slots, self.factors[k])


class PoseGroup(_PackedGroup):
    kernels = (pose_terms,)

    def columns(self, factor):
        return [(factor.output, 0)] + [(v, 0) for v in factor.inputs]

    def finish(self, slots):
        self.slots, X = slots, self.layout
        n = len(self.factors)
        self.idx, self.par = np.zeros((n, 6), np.int64), np.zeros((n, 19))
        self.scratch = (np.empty((7, 15)), np.empty(15, np.int64), np.empty(7))     # pose_terms' J, slots, eps
        self.enabled = np.ones(n, np.bool_)
        blocks = []
        for k, f in enumerate(self.factors):
            joint = isinstance(f.function, OffsetJoint)
            theta, prev = f.inputs if joint else (None, f.inputs[0])
            self.idx[k] = [X.offset(f.output), X.offset(prev), X.offset(theta) if joint else -1,
                           slots(f.output), slots(prev), slots(theta)]
            self.bound.bind(f.function, "offset_pos", self.par[k, 0:3])
            self.bound.bind(f.function, "offset_quat", self.par[k, 3:7])
            if joint:
                self.bound.bind(f.function, "axis", self.par[k, 7:10])
            self.bind_precision(f, self.par[k, 10:17])
            # the kernel's weights are (prev, theta), the factor's (theta, prev): a reversed view
            self.bound.bind(f, "weights", self.par[k, 17:19][::-1] if joint else self.par[k, 17:18])
            blocks.append((_block(slots(f.output), 7) + _block(slots(prev), 7) + [slots(theta)], POSE_LO, POSE_HI))
        self.dense, self.fallbacks = [(b[0],) for b in blocks], np.zeros(len(blocks), np.bool_)
        return blocks

    def refresh(self):
        self.refresh_bound(self.enabled)

    def assemble(self, H, g):
        self.pose_terms(H, g, self.layout.X, self.idx, self.par, self.enabled, *self.scratch)
        self.fallback(H, g, self.enabled)


class DriveGroup(_PackedGroup):
    """Base pose factors first, then arm-root factors (each list in the order added)."""

    kernels = (drive_terms,)

    def add(self, factor):
        super().add(factor)
        self.factors.sort(key=lambda f: not isinstance(f.function, DiffDrive))

    def columns(self, factor):
        return [(factor.output, 0)] + [(v, 0) for v in factor.inputs]

    def finish(self, slots):
        self.slots, X = slots, self.layout
        base = [f for f in self.factors if isinstance(f.function, DiffDrive)]
        root = [f for f in self.factors if not isinstance(f.function, DiffDrive)]
        self.base_idx, self.base_par = np.zeros((len(base), 4), np.int64), np.zeros((len(base), 11))
        self.root_idx, self.root_par = np.zeros((len(root), 4), np.int64), np.zeros((len(root), 22))
        self.sensed = np.zeros((len(self.factors), 2), np.int64)
        self.drives = []
        self.enabled = np.ones(len(self.factors), np.bool_)
        blocks = []
        for k, f in enumerate(self.factors):
            wheels, previous_pose, previous_wheels = f.inputs
            self.sensed[k] = [X.offset(previous_pose), X.offset(previous_wheels)]
            dim = f.output.dim
            row = [X.offset(f.output), X.offset(wheels), slots(f.output), slots(wheels)]
            if k < len(base):
                self.base_idx[k] = row
                self.bind_precision(f, self.base_par[k, 7:10])
                self.drives.append(f.function)
            else:
                r = k - len(base)
                self.root_idx[r] = row
                self.bound.bind(f.function.outer, "offset_pos", self.root_par[r, 7:10])
                self.bound.bind(f.function.outer, "offset_quat", self.root_par[r, 10:14])
                self.bind_precision(f, self.root_par[r, 14:21])
                self.drives.append(f.function.inner)
            blocks.append((_block(slots(f.output), dim) + _block(slots(wheels), 2),))
        self.n_base = len(base)
        self.dense, self.fallbacks = [(b[0],) for b in blocks], np.zeros(len(blocks), np.bool_)
        return blocks

    def refresh(self):
        self.refresh_bound(self.enabled)
        nb = self.n_base
        for k, (factor, drive) in enumerate(zip(self.factors, self.drives)):
            par, kappa = (self.base_par[k], 10) if k < nb else (self.root_par[k - nb], 21)
            par[5], par[6], par[kappa] = drive.radius, drive.separation, factor.weights[0]

    def assemble(self, H, g):
        self.drive_terms(H, g, self.layout.X, self.base_idx, self.base_par, self.root_idx, self.root_par, self.sensed,
                    self.enabled)
        self.fallback(H, g, self.enabled)


class PoseLowering(GaussNewtonLowering):
    def accepts(self, factor) -> bool:
        return _plain(factor)

    def new_group(self, layout):
        return PoseGroup(layout)


class DriveLowering(GaussNewtonLowering):
    """DiffDrive base factors and Composite(BaseToRoot, DiffDrive) root factors."""

    def accepts(self, factor) -> bool:
        fn = factor.function
        drive = fn if isinstance(fn, DiffDrive) else getattr(fn, "inner", None)
        if not isinstance(drive, DiffDrive) or not _plain(factor):
            return False
        return fn is drive or isinstance(fn.outer, BaseToRoot)

    def new_group(self, layout):
        return DriveGroup(layout)
