"""The names every tool uses, from the core's one registry (names.hpp, law.hpp,
policy.hpp): laws, switching functions, switching policies and their options, law terms."""
from __future__ import annotations

from typing import Mapping

import numpy as np

from .._ext import _core
from .checks import choice

#: The names every tool uses, from the core's one registry (names.hpp).
NAMES = _core.NAMES


CONTROLLERS = {name: _core.ControlLaw(value) for name, value in NAMES["control_laws"].items()}


SWITCHING_FUNCTIONS = {name: _core.SwitchingFunction(value) for name, value in NAMES["switching_functions"].items()}


#: The allocations while the servo moves (tilt control), by name.
TILT_ALLOCATIONS = {name: _core.TiltAllocation(value) for name, value in NAMES["tilt_allocations"].items()}


#: The switching policies of the core's registry, by name, and their options' defaults.
SWITCHING_POLICIES = {entry["name"]: entry for entry in _core.switching_policies()}


#: Each law's display name, from the core's registry of laws (law.hpp).
LAW_DISPLAY = {law["name"]: law["display"] for law in _core.laws()}


#: The law's terms (a scenario's controller.law_terms) and their defaults.
LAW_TERMS = {key: value for key, value in _core.LawTerms().to_dict().items()}


def make_policy(name: str, options: Mapping[str, float] | None,
                base: _core.PolicyParams | None = None) -> _core.PolicyParams:
    """The core's PolicyParams for the policy `name` with `options` (its documented
    parameters, see SWITCHING_POLICIES) over `base`'s values (default: the registry's
    defaults); ValueError naming a wrong key or value."""
    entry = choice("switching_policy", name, SWITCHING_POLICIES)
    policy = _core.PolicyParams() if base is None else _core.PolicyParams(base)
    policy.kind = entry["kind"]
    if options is None:
        return policy
    if not isinstance(options, Mapping):
        raise ValueError(f"policy_options must be a dict of option names to numbers, got {options!r}")
    for key, value in options.items():
        if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
            raise ValueError(f"policy_options[{key!r}] must be a number, got {value!r}")
        policy.set_option(str(key), float(value))  # the core names a key or value it refuses
    return policy


def policy_name(policy) -> str:
    return next(name for name, entry in SWITCHING_POLICIES.items() if entry["kind"] == policy.kind)
