"""fg_engine, conjugate exponential-family half: a Gaussian-mixture map learned by streaming CAVI.

`GaussianMixtureMap` (a variable: K components, Dirichlet weights, Normal-Wishart over position,
fixed-precision Gaussian over colour; sufficient statistics instead of points), its port
`PointCloudObservation` (frames of points (n, 6)), and its update rule `StreamingCAVI` (one CAVI
pass per frame, re-seeding of unused components), registered in `fg_engine.defaults.default_rules()`;
a level can configure its own: `level.rules[GaussianMixtureMap] = StreamingCAVI(...)`.
"""
from fg_engine.exponential.candidates import AllComponents, CandidateSearch, NearestComponents
from fg_engine.exponential.cavi import FrameReport, StreamingCAVI
from fg_engine.exponential.evidence import PointCloudObservation
from fg_engine.exponential.mixture import GaussianMixtureMap, PlugInMixture
from fg_engine.exponential.posterior import MixturePosterior
from fg_engine.exponential.prior import MixturePrior
from fg_engine.exponential.statistics import SufficientStatistics

__all__ = ["AllComponents", "CandidateSearch", "FrameReport", "GaussianMixtureMap", "MixturePosterior",
           "MixturePrior", "NearestComponents", "PlugInMixture", "PointCloudObservation", "StreamingCAVI",
           "SufficientStatistics"]
