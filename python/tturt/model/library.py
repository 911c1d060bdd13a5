"""What the package ships: the vehicles, the controller presets and the gain sets
(data/ in the tree, beside the modules when installed), and their loaders."""
from __future__ import annotations

from pathlib import Path
from typing import Any, Mapping, Sequence

from .._ext import _core
from ..files.jsonio import json_text
from ..files.text import read_json
from .checks import as_vector

#: The installed package (tturt/): its shared data, data/ in the tree (vehicles, presets, gains).
PACKAGE_DIR = Path(__file__).resolve().parent.parent


#: Named gain sets shipped with the package (besides "table1", the paper's Table 1).
GAIN_SETS = ("table1", "tuned", "robust")


def load_gains(source: str) -> dict:
    """A gains mapping from a named set ("tuned") or a JSON file holding either the
    mapping itself or {"gains": mapping} (what tturt tune writes)."""

    path = PACKAGE_DIR / "gains" / f"{source}.json" if source in GAIN_SETS else Path(source)
    try:
        data = read_json(path)
    except ValueError as exc:
        raise ValueError(f"gains: {exc}") from None
    if isinstance(data, dict) and isinstance(data.get("gains"), dict):
        data = data["gains"]
    if not isinstance(data, dict):
        raise ValueError(f"gains: {source}: expected a mapping of kp, kd, p, lambda, a")
    return data


def make_gains(gains: Mapping[str, Sequence[float]] | _core.Gains | str | None,
               base: _core.Gains | None = None) -> _core.Gains:
    """Gains from "table1", "tuned", a JSON file, or a mapping of kp, kd, p, lambda, a
    (each 6 values, eta order [x, y, z, roll, pitch, yaw]); missing entries keep `base`'s
    (default: Table 1's)."""
    if gains is None or (isinstance(gains, str) and gains == "table1"):
        return _core.Gains.table1()
    if isinstance(gains, _core.Gains):
        return gains
    if isinstance(gains, str):
        gains = load_gains(gains)
    if not isinstance(gains, Mapping):
        raise ValueError(f"gains must be 'table1', 'tuned', a JSON file or a mapping, got {gains!r}")
    result = _core.Gains.table1() if base is None else _core.Gains(base)
    for key, value in gains.items():
        attribute = {"lambda": "lambda_"}.get(key, key)
        if attribute not in ("kp", "kd", "p", "lambda_", "a"):
            raise ValueError(f"unknown gain {key!r}; use kp, kd, p, lambda, a")
        setattr(result, attribute, as_vector(f"gains[{key!r}]", value))
    return result


#: The vehicles shipped with the package, by name: vehicles/<name>.yaml.
VEHICLES_DIR = PACKAGE_DIR / "vehicles"


VEHICLES = tuple(sorted(p.stem for p in VEHICLES_DIR.glob("*.yaml")))


#: The controller presets shipped with the package, by name: presets/<name>.yaml.
PRESETS_DIR = VEHICLES_DIR.with_name("presets")


PRESETS = tuple(sorted(p.stem for p in PRESETS_DIR.glob("*.yaml")))


#: What a preset sets of the controller (the hardware's tilt duration, limits and gate stay).
PRESET_FIELDS = ("law", "switching_function", "gains", "law_terms", "policy", "tilt_control", "tilt_allocation",
                 "continuous_tilt")


#: Where bare names in parameter files are looked up (`vehicle: tturt-long`, `controller: real-water`).
SEARCH_DIRS = [str(VEHICLES_DIR), str(PRESETS_DIR)]
#: A study's gain set that means "the preset's own gains" (a sweep's variant, a map's gains).
PRESET_GAINS = "preset"


def check_preset_gains(gains: str, preset: Any) -> None:
    """ValueError unless gains PRESET_GAINS come with a preset to take them from."""
    if gains == PRESET_GAINS and preset is None:
        raise ValueError(f"gains {PRESET_GAINS!r} takes the preset's: give a preset too")


def load_preset(source: Any) -> _core.ControllerParams:
    """A controller preset from a shipped name or a YAML file (ValueError naming `preset`)."""

    if not isinstance(source, (str, Path)):
        raise ValueError(f"preset must be a preset name {list(PRESETS)} or a YAML file, got {source!r}")
    text = str(source)
    if text in PRESETS:
        text = str(PRESETS_DIR / f"{text}.yaml")
    elif "/" not in text and not Path(text).suffix:
        raise ValueError(f"preset: unknown preset {text!r}; choose one of {', '.join(PRESETS)} or give a YAML file")
    try:
        return _core.ControllerParams.from_file(text, SEARCH_DIRS)
    except ValueError as exc:
        raise ValueError(f"preset: {exc}") from None


def load_vehicle(source: Any, name: str = "vehicle") -> _core.VehicleParams:
    """A vehicle from a shipped name, a YAML file, a mapping of its fields, or itself;
    checked (ValueError naming `name`, the file and the field)."""

    if isinstance(source, _core.VehicleParams):
        vehicle = source
    elif isinstance(source, (str, Path)):
        text = str(source)
        if text in VEHICLES:
            vehicle = _core.VehicleParams.from_file(str(VEHICLES_DIR / f"{text}.yaml"), validate=True)
        elif "/" not in text and not Path(text).suffix:
            raise ValueError(f"{name}: no shipped vehicle {text!r}; choose one of {list(VEHICLES)} or give a YAML file")
        else:
            try:
                vehicle = _core.VehicleParams.from_file(text, SEARCH_DIRS, validate=True)
            except ValueError as exc:
                raise ValueError(f"{name}: {exc}") from None
    elif isinstance(source, Mapping):
        vehicle = _core.VehicleParams.from_yaml(json_text(source), name)
    else:
        raise ValueError(f"{name} must be a vehicle name {list(VEHICLES)}, a YAML file or a mapping, got {source!r}")
    try:
        vehicle.validate()
    except ValueError as exc:
        raise ValueError(f"{name}.{exc}") from None
    return vehicle
