"""The pick & place retry model: approach parameters and the `pick_place` level."""
from models.pick_place.approaches import Approach, ApproachError, Grasp, default_approaches
from models.pick_place.level import (OUTCOMES, PickPlaceHandles, declare_pick_place, link_start, report_exhausted,
                                     retry_likelihood, retry_transition)

__all__ = ["Approach", "ApproachError", "Grasp", "OUTCOMES", "PickPlaceHandles", "declare_pick_place",
           "default_approaches", "link_start", "report_exhausted", "retry_likelihood", "retry_transition"]
