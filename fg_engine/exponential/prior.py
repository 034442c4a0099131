"""The conjugate prior of the Gaussian-mixture map, one set of numbers shared by every component.

Per component k (D = 3 position dimensions, 3 colour channels):

    pi ~ Dirichlet(concentration * 1_K)                      mixing weights
    Lambda_k ~ Wishart(W0, nu0),  W0 = (nu0 * covariance)^-1   position precision
    mu_k | Lambda_k ~ N(m0_k, (beta0 Lambda_k)^-1)            position mean (Normal-Wishart, i.e.
                                                              Normal-Inverse-Wishart over the covariance)
    a_k ~ N(a0_k, (colour_strength * tau)^-1 I)               colour mean
    x | z=k ~ N(mu_k, Lambda_k^-1),  c | z=k ~ N(a_k, tau^-1 I), tau = colour_noise^-2 (fixed)

`covariance` is the prior's guess of a component's covariance (the plug-in covariance of a
component that has seen no points); the strengths are pseudo-counts. The prior locations m0_k and
a0_k are not here: they are set when a component is seeded on a point.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from fg_engine.errors import ModelError

DIM = 3


def _default_covariance() -> np.ndarray:
    return np.eye(DIM) * 0.1 ** 2


@dataclass(frozen=True, eq=False)
class MixturePrior:
    """concentration: Dirichlet pseudo-count per component (> 0); mean_strength: beta0 (> 0);
    covariance (3, 3) SPD, metres^2; covariance_strength: nu0 (> 2); colour_noise: the fixed colour
    standard deviation (> 0, colour units); colour_strength: pseudo-count of the colour-mean prior (> 0)."""

    concentration: float = 1.0
    mean_strength: float = 1.0
    covariance: np.ndarray = field(default_factory=_default_covariance)
    covariance_strength: float = 5.0
    colour_noise: float = 0.1
    colour_strength: float = 1.0

    def __post_init__(self) -> None:
        covariance = np.array(self.covariance, dtype=float)
        if covariance.shape != (DIM, DIM) or not np.isfinite(covariance).all():
            raise ModelError(f"MixturePrior.covariance must be a finite (3, 3) array, got shape {covariance.shape}")
        if not np.allclose(covariance, covariance.T) or np.linalg.eigvalsh(covariance).min() <= 0:
            raise ModelError("MixturePrior.covariance must be symmetric positive definite")
        for name in ("concentration", "mean_strength", "colour_noise", "colour_strength"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value > 0):
                raise ModelError(f"MixturePrior.{name} must be finite and > 0, got {value!r}")
        if not (np.isfinite(self.covariance_strength) and self.covariance_strength > DIM - 1):
            raise ModelError(f"MixturePrior.covariance_strength (nu0) must be > {DIM - 1}, got {self.covariance_strength!r}")
        covariance.setflags(write=False)
        object.__setattr__(self, "covariance", covariance)

    @property
    def scale(self) -> np.ndarray:
        """Psi0 = W0^-1 = nu0 * covariance, (3, 3)."""
        return self.covariance_strength * self.covariance

    @property
    def colour_precision(self) -> float:
        """tau, the fixed precision of a colour about its component's colour mean."""
        return 1.0 / self.colour_noise ** 2

    @property
    def colour_mean_precision(self) -> float:
        """Prior precision of a component's colour mean, colour_strength * tau."""
        return self.colour_strength * self.colour_precision
