"""Pose beliefs and the pose factor of the kinematic chain.

A `PoseBelief` holds [t (3), q (4)] in generalised coordinates (order, 7); after every gradient
step its quaternion is put back on the unit sphere. A `PoseFactor` is a Gaussian factor between
poses whose quaternion error is taken up to sign (q and -q are one rotation): when the belief
and the prediction lie in opposite hemispheres the prediction's quaternion is negated (and so
its Jacobian rows), which leaves the energy continuous away from the equator.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from fg_engine.continuous import Constrained, GaussianFactor


@dataclass(eq=False)
class PoseBelief(Constrained):
    """Link pose belief, dim 7 ([x, y, z, qw, qx, qy, qz]), order 2 by default."""

    dim: int = field(default=7)
    order: int = field(default=2)

    def project(self) -> None:
        q = self.mean[0, 3:]
        q /= max(np.linalg.norm(q), 1e-12)

    def compiled_projection(self):
        return ((3, 4),), ()

    @property
    def position(self) -> np.ndarray:
        return self.mean[0, :3]

    @property
    def quaternion(self) -> np.ndarray:
        return self.mean[0, 3:]


class PoseFactor(GaussianFactor):
    """y ~ N(g(x), 1/pi) for a 7-D pose y with the quaternion compared up to sign."""

    def error(self):
        values = [v.mean[row] for v, row in zip(self.inputs, self.input_rows)]
        prediction, jacobians = self.function.evaluate(*values)
        y = self.target()
        if float(y[3:] @ prediction[3:]) < 0.0:
            prediction = prediction.copy()
            prediction[3:] *= -1.0
            jacobians = [j.copy() for j in jacobians]
            for j in jacobians:
                j[3:] *= -1.0
        return y - prediction, jacobians
