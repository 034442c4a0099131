"""Domain exceptions. Every message names the offending variable, factor, level or port."""
from __future__ import annotations


class ModelError(ValueError):
    """A model declaration that cannot be right."""


class ShapeError(ModelError):
    """A table or vector whose shape does not match the variables it is declared over."""


class NormalisationError(ModelError):
    """A probability table whose columns (or a vector) do not sum to 1."""


class InvalidEntryError(ModelError):
    """A negative, NaN or infinite entry where a probability or finite number is required."""


class UnknownNameError(ModelError):
    """A reference to a variable, factor, level, control or port that was never declared."""


class DuplicateNameError(ModelError):
    """A second declaration under a name already taken."""


class UnknownModalityError(UnknownNameError):
    """An event source (or goal-reached event) registered for a modality that is neither an
    observation port of the graph nor a sink declared for the scheduler's caller."""


class UndeclaredControlError(UnknownNameError):
    """A transition or policy that refers to a control that was not declared as one."""


class CyclicHierarchyError(ModelError):
    """A link that would make the level hierarchy cyclic."""


class ObservationError(ModelError):
    """A datum fed to an observation port that the port cannot take."""
