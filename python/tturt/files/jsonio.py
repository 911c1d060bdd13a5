"""JSON as tturt writes and reads it: the one convention of every file (inf and nan as
strings), and mappings as the JSON text the core's YAML reader takes. A leaf: it imports
nothing of the package."""
from __future__ import annotations

import json
import math
from typing import Any, Mapping

import numpy as np


def to_json(value: Any) -> Any:
    """JSON has no inf/nan: write them as the strings "inf", "-inf", "nan" (numpy scalars
    as plain numbers). The one convention of every file tturt writes."""
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return "inf" if value > 0 else ("-inf" if value < 0 else "nan")
    if isinstance(value, dict):
        return {str(k): to_json(v) for k, v in value.items()}
    if isinstance(value, (tuple, list)):
        return [to_json(v) for v in value]
    return value


def from_json(value: Any) -> Any:
    """to_json's inverse: the strings "inf", "-inf", "nan" as floats."""
    if isinstance(value, str) and value in ("inf", "-inf", "nan"):
        return float(value)
    if isinstance(value, dict):
        return {k: from_json(v) for k, v in value.items()}
    if isinstance(value, list):
        return [from_json(v) for v in value]
    return value


def json_text(mapping: Mapping) -> str:
    """A mapping (arrays, tuples and nested mappings in it) as JSON text, which the C++
    YAML reader takes (inf as "inf")."""

    def plain(value):
        if isinstance(value, np.ndarray):
            return value.tolist()
        if isinstance(value, Mapping):
            return {str(k): plain(v) for k, v in value.items()}
        if isinstance(value, (list, tuple)):
            return [plain(v) for v in value]
        return value

    return json.dumps(to_json(plain(mapping)))
