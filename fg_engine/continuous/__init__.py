"""fg_engine, continuous half: predictive coding by gradient flow on Gaussian variables.

Gaussian factors y ~ N(g(x), 1/pi) (`GaussianFactor`, `GaussianObservation`) hold a
`GenerativeFunction` with its closed-form Jacobians; `DynamicsFactor` x' ~ N(sum of forces, 1/pi)
carries attractors and repulsors; `Proprioception` ties beliefs to sensed joints and to an
`Action` variable. Its rules, `GradientFlow` (Gaussian), `ActionFlow` (Action) and `Hold`
(Clamped), are registered in `fg_engine.defaults.default_rules()`.
"""
from fg_engine.continuous.dynamics import DynamicsFactor, Force
from fg_engine.continuous.events import GoalReached, GoalTimeout, Grasped, GraspFailed
from fg_engine.continuous.factors import Clamp, ContinuousFactor, GaussianFactor, GaussianObservation
from fg_engine.continuous.flow import ActionFlow, GradientFlow, Hold
from fg_engine.continuous.forces import Attractor, LimitRepulsor, Rest
from fg_engine.continuous.functions import Composite, Constant, GenerativeFunction, Linear
from fg_engine.continuous.links import GoalAverage
from fg_engine.continuous.newton import GaussNewtonFlow
from fg_engine.continuous.precision import Precision
from fg_engine.continuous.proprioception import Proprioception
from fg_engine.angles import wrap
from fg_engine.continuous.variables import Action, AngleBelief, Clamped, Constrained

__all__ = [
    "Action", "ActionFlow", "AngleBelief", "Attractor", "Clamp", "Clamped", "Hold", "Composite", "Constant", "Constrained", "ContinuousFactor",
    "DynamicsFactor", "Force", "GaussNewtonFlow", "GaussianFactor", "GaussianObservation", "GenerativeFunction", "GoalAverage",
    "GoalReached", "GoalTimeout", "GradientFlow", "Grasped", "GraspFailed", "LimitRepulsor", "Linear", "Rest", "Precision", "Proprioception", "wrap",
]
