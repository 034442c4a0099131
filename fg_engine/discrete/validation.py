"""Checks on user tables, raising the ModelError family with the offending node's name."""
from __future__ import annotations

from typing import Sequence

import numpy as np

from fg_engine.errors import InvalidEntryError, NormalisationError, ShapeError

#: how far a column sum may be from 1 (tables typed in by hand are rounded)
NORMALISATION_TOLERANCE = 1e-6


def as_table(table: object, what: str) -> np.ndarray:
    try:
        array = np.array(table, dtype=float)
    except (TypeError, ValueError) as err:
        raise InvalidEntryError(f"{what}: table is not numeric ({err})") from None
    return array


def check_shape(array: np.ndarray, expected: Sequence[int], what: str, axes: str) -> None:
    if array.shape != tuple(expected):
        raise ShapeError(f"{what}: table has shape {array.shape}, expected {tuple(expected)} ({axes})")


def check_finite(array: np.ndarray, what: str) -> None:
    if np.isnan(array).any():
        raise InvalidEntryError(f"{what}: table has NaN entries")
    if not np.isfinite(array).all():
        raise InvalidEntryError(f"{what}: table has infinite entries")


def check_probabilities(array: np.ndarray, what: str) -> None:
    """Entries finite and >= 0, every column along axis 0 summing to 1."""
    check_finite(array, what)
    if (array < 0).any():
        raise InvalidEntryError(f"{what}: table has negative entries (min {array.min():.3g})")
    sums = array.sum(axis=0)
    bad = np.abs(sums - 1.0) > NORMALISATION_TOLERANCE
    if bad.any():
        where = tuple(int(i) for i in np.argwhere(bad)[0]) if sums.ndim else ()
        value = float(sums[where]) if sums.ndim else float(sums)
        place = f"column {where} of axis 0" if where else "the vector"
        raise NormalisationError(f"{what}: {place} sums to {value:.6g}, not 1")


def probability_table(table: object, expected: Sequence[int], what: str, axes: str) -> np.ndarray:
    array = as_table(table, what)
    check_shape(array, expected, what, axes)
    check_probabilities(array, what)
    return array
