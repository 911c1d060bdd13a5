"""The checks of every argument a user gives (simulate's, the tools'): each returns the
value in its proper type or raises a ValueError naming the argument; the ranges are the
core's to check, with the same names."""
from __future__ import annotations

import math
from typing import Any, Mapping

import numpy as np

from .._ext import _core

def as_vector(name: str, value: Any, size: int = 6) -> np.ndarray:
    """`value` as a finite float64 vector of `size`, else ValueError naming `name`."""
    try:
        array = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be {size} numbers, got {value!r}") from exc
    if array.shape != (size,):
        raise ValueError(f"{name} must have shape ({size},), got {array.shape}")
    if not np.all(np.isfinite(array)):
        raise ValueError(f"{name} must be finite, got {shortest_list(array)}")
    return array


def as_duration(name: str, value: Any, *, positive: bool = False) -> float:
    """`value` as a finite, non-negative (or positive) float, else ValueError."""
    try:
        number = float(value)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be a number of seconds, got {value!r}") from exc
    if not math.isfinite(number) or number < 0.0 or (positive and number == 0.0):
        bound = "> 0" if positive else ">= 0"
        raise ValueError(f"{name} must be finite and {bound}, got {shortest(number)}")
    return number


def shortest(value: float) -> str:
    """A number in its shortest exact form for messages: -3, 0.1, 1e+20, inf."""
    text = repr(float(value))
    return text[:-2] if text.endswith(".0") else text


def shortest_list(values) -> str:
    """Numbers in their shortest exact form for messages: [1, 0.5, inf], not [1.0, 0.5, inf]."""
    return "[" + ", ".join(shortest(v) for v in np.asarray(values, dtype=float).ravel()) + "]"


def as_number(name: str, value: Any) -> float:
    """`value` as a float (inf allowed, NaN not), else ValueError naming `name`;
    the range is the core's to check, with the same name."""
    try:
        number = float(value)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be a number, got {value!r}") from exc
    if math.isnan(number):
        raise ValueError(f"{name} must not be NaN")
    return number


def as_seed(value: Any) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or not 0 <= int(value) < 2**64:
        raise ValueError(f"seed must be a whole number in [0, 2**64), got {value!r}")
    return int(value)


def choice(name: str, value: str, options: Mapping[str, Any]) -> Any:
    if not isinstance(value, str) or value not in options:  # a list or mapping is no name (nor hashable)
        raise ValueError(f"unknown {name} {value!r}; choose one of {sorted(options)}")
    return options[value]


def thruster_set(name: str, indices: Any) -> list[bool]:
    """Indices 0..3 as four flags, else ValueError naming `name`."""
    if isinstance(indices, (int, np.integer)) or isinstance(indices, (str, bytes)):
        raise ValueError(f"{name} must be a list of thruster indices 0..3, got {indices!r}")
    try:
        items = list(indices)
    except TypeError as exc:
        raise ValueError(f"{name} must be a list of thruster indices 0..3, got {indices!r}") from exc
    for index in items:  # whole numbers as Python has them; the rule on their values is the core's
        if isinstance(index, bool) or not isinstance(index, (int, np.integer)):
            raise ValueError(f"{name}: thruster indices are whole numbers 0..3, got {index!r}")
    return list(_core.thruster_flags(name, [float(i) for i in items]))


def as_bool(name: str):
    def convert(value):
        if not isinstance(value, (bool, np.bool_)):
            raise ValueError(f"{name} must be true or false, got {value!r}")
        return bool(value)
    return convert


class InputWarning(UserWarning):
    """Input that is read, but likely not what was meant (an empty scenario file, a log
    whose end cannot be read): the command line prints it as one line on stderr."""
