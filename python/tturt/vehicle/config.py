"""`tturt config`: tturt-controller's configuration files.

tturt-controller reads YAML (config/controller.yaml is the annotated template,
docs/parameters.md the reference). Releases before 0.2 read TOML; `migrate_toml` turns
such a file into the YAML of the same configuration, judged by the daemon's own reader
and validation (tturt._node), so a migrated file is one the daemon accepts.
"""
from __future__ import annotations

import json
import math
import re

#: Old layout -> new: [table] key -> the key's path in the YAML configuration. The TOML
#: tables and keys of tturt-controller before 0.2, every one of them.
TOML_KEYS: dict[str, dict[str, tuple[str, ...]]] = {
    "loop": {key: ("loop", key) for key in ("rate", "status_rate", "realtime", "priority")},
    "lcm": {"url": ("lcm", "url")},
    "channels": {key: ("channels", key) for key in ("state", "setpoint", "thrust", "status")},
    "controller": {
        **{key: ("controller", key) for key in ("law", "switching_function", "tilt_duration", "position_reference",
                                                 "angle_reference", "tilt_control", "failed_thrusters")},
        "switching_policy": ("controller", "policy", "name"),
    },
    "policy": {},  # any option of the chosen policy -> controller.policy.<option> (the daemon checks the name)
    "gains": {key: ("controller", "gains", key) for key in ("kp", "kd", "p", "lambda", "a")},
    "limits": {
        "max_thrust": ("controller", "max_thrust"),
        "max_tilt_error": ("controller", "max_tilt_error"),
        **{key: ("limits", key) for key in ("state_timeout", "workspace_min", "workspace_max", "max_setpoint_tilt",
                                             "max_state_distance", "max_state_tilt", "max_state_speed",
                                             "max_state_rate")},
    },
}


def _toml_module():
    try:
        import tomllib  # Python 3.11+
    except ModuleNotFoundError:  # Python 3.10
        try:
            import tomli as tomllib
        except ModuleNotFoundError:
            raise ValueError("reading TOML needs Python 3.11 or later, or the tomli package "
                             "(pip install tomli)") from None
    return tomllib


def _one_line(text: str) -> str:
    return " ".join(str(text).split())


def _flow(value, where: str) -> str:
    """`value` as YAML flow text: JSON (valid YAML), except that non-finite numbers, which JSON
    has not, are the plain YAML scalars .inf, -.inf and .nan (a quoted "inf" would be a string
    to the daemon's reader, which wants a number)."""
    if isinstance(value, dict):
        return "{" + ", ".join(f"{json.dumps(str(k), ensure_ascii=False)}: {_flow(v, where)}"
                               for k, v in value.items()) + "}"
    if isinstance(value, list):
        return "[" + ", ".join(_flow(v, where) for v in value) + "]"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isnan(value):
            return ".nan"
        if math.isinf(value):
            return ".inf" if value > 0 else "-.inf"
        return repr(value)
    if isinstance(value, str):
        return json.dumps(value, ensure_ascii=False)
    # TOML's dates and times: no key of the configuration takes one
    raise ValueError(f"{where}: expected a number, true/false, a string or a list, got a date/time "
                     f"({_one_line(value)})")


def _set(tree: dict, path: tuple[str, ...], value) -> None:
    for name in path[:-1]:
        tree = tree.setdefault(name, {})
    tree[path[-1]] = value


def _nested(document: dict, source: str) -> tuple[dict, dict[str, str]]:
    """The old layout's tables -> the new layout's nested mapping, and each new path's
    old name ("controller.max_thrust" -> "[limits] max_thrust") for error messages."""
    nested: dict = {}
    old_names: dict[str, str] = {}
    tables = ", ".join(f"[{t}]" for t in TOML_KEYS)
    for table, entries in document.items():
        if table not in TOML_KEYS:
            if isinstance(entries, dict):
                raise ValueError(f"{source}: [{table}]: unknown table; the tables are {tables}")
            raise ValueError(f"{source}: {table}: a key outside any table; the tables are {tables}")
        if not isinstance(entries, dict):
            raise ValueError(f"{source}: [{table}]: expected a table, got "
                             f"{'an array of tables' if isinstance(entries, list) else 'a value'}")
        known = TOML_KEYS[table]
        for key, value in entries.items():
            name = f"[{table}] {key}"
            if table == "policy":
                path = ("controller", "policy", key)
            elif key in known:
                path = known[key]
            else:
                raise ValueError(f"{source}: {name}: unknown key; [{table}] has {', '.join(known)}")
            if table == "policy" and key == "name":  # would set the policy, not an option of it
                raise ValueError(f"{source}: {name}: unknown key; the policy is [controller] switching_policy, "
                                 "[policy] holds its options")
            _flow(value, f"{source}: {name}")  # a date/time is refused here, naming the key
            _set(nested, path, value)
            old_names[".".join(path)] = name
    return nested, old_names


def _located(message: str, source: str, old_names: dict[str, str]) -> str:
    """The daemon's "source:line: field: why" about the converted text -> "source: [table] key:
    field: why": its line numbers are the converted text's, the TOML key is the user's."""
    match = re.match(re.escape(source) + r"(?::\d+)?: (.*)", message, re.S)
    rest = _one_line(match.group(1) if match else message)
    field = re.split(r"[\[: ]", rest, maxsplit=1)[0]
    while field and field not in old_names:
        field = field.rpartition(".")[0]
    return f"{source}: {old_names[field]}: {rest}" if field else f"{source}: {rest}"


def migrate_toml(text: str, source: str = "<toml>") -> str:
    """A tturt-controller TOML configuration (before tturt 0.2) -> the YAML of the same
    configuration, fully written out and annotated: a header saying where it comes from,
    then every key (those the TOML did not set at their defaults).

    Every table and key must be one of the old layout's (TOML_KEYS; [policy] takes the
    chosen policy's options); the values are judged by the daemon's reader and validation.
    [policy] spread_ticks keeps following the loop rate unless the TOML sets it.
    Raises ValueError "source: ..." on one line: not TOML, an unknown table or key (named
    `[table] key`), or a value the daemon refuses (its message, after the TOML key)."""
    from .._ext import _node

    tomllib = _toml_module()
    try:
        document = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ValueError(f"{source}: not valid TOML: {_one_line(exc)}") from None
    nested, old_names = _nested(document, source)
    try:
        config = _node.parse_controller_config(_flow(nested, source), source)
    except ValueError as exc:
        raise ValueError(_located(str(exc), source, old_names)) from None
    origin = _one_line(source)
    header = (f"# Converted from {origin} (TOML, tturt before 0.2) by `tturt config migrate`: its values,\n"
              "# every other key at its default.\n")
    return header + _node.format_controller_config(config)


# --- tturt config ---------------------------------------------------------------------------

def _table(rows: list[dict]) -> str:
    def cell(text: str) -> str:
        return str(text).replace("|", "\\|")

    lines = ["| key | kind | default | unit | meaning |", "|---|---|---|---|---|"]
    for r in rows:
        if r["kind"] == "section":
            lines.append(f"| **{cell(r['path'])}** | section | | | {cell(r['doc'])} |")
        else:
            default = f"`{cell(r['default'])}`" if r["default"] != "" else ""
            lines.append(f"| `{cell(r['path'])}` | {cell(r['kind'])} | {default} | {cell(r['unit'])} | {cell(r['doc'])} |")
    return "\n".join(lines)


def reference_markdown() -> str:
    """docs/parameters.md, from the core's descriptions (a test keeps the file equal to it)."""
    from .._ext import _core, _node
    from ..model.library import VEHICLES

    return "\n".join([
        "# Parameter files",
        "",
        "<!-- Generated by `tturt config reference > docs/parameters.md` from the one description of each",
        "     struct in the C++ core (cpp/src/core/serialize.cpp, cpp/src/node/config.cpp); do not edit. -->",
        "",
        "Every tool reads the same YAML files (JSON is YAML too), through one description of each",
        "parameter struct in the C++ core. Units are SI, angles in radians (a value over a full",
        "turn where radians belong is refused: it was degrees). Every key is optional: a missing",
        "one keeps its default. Unknown keys, wrong types, duplicate keys, empty values and a",
        "second YAML document are errors naming the file, the line and the key.",
        "",
        "A string where a section belongs names a file holding it: `vehicle: tturt-long` is a",
        f"shipped vehicle ({', '.join(VEHICLES)}; in `tturt/vehicles/` of the package),",
        "`vehicle: ../boats/mine.yaml` a file relative to the file that names it.",
        "",
        "## Scenario",
        "",
        "One closed-loop run: what `tturt simulate --scenario FILE` (also `sweep`, `map`, `sil`),",
        "`tturt-sim --config FILE` and `tturt.RunSpec.load` read and `RunSpec.save` /",
        "`tturt simulate --write-spec` write. `tturt sil` gives the whole scenario to both daemons:",
        "the plant's parts to `tturt-sim`, the vehicle and the controller to `tturt-controller`.",
        "",
        _table(_core.Scenario.describe()),
        "",
        "Switching policy options apply to the policies named in brackets; the others ignore them.",
        "`sensors` is read by `tturt-sim` only (`tturt simulate` senses at every control tick).",
        "",
        "## Vehicle",
        "",
        "A vehicle file (`data/vehicles/tturt.yaml` is the paper's TTURT, the default",
        "everywhere; `tturt-long.yaml` an example of another vehicle). `--vehicle NAME|FILE` on",
        "every command, `vehicle=` in Python.",
        "",
        _table(_core.VehicleParams.describe()),
        "",
        "## tturt-controller configuration",
        "",
        "`tturt-controller --config FILE` (template: `config/controller.yaml`, from",
        "`tturt config show`). The controller section is the scenario's, with the daemon's",
        "defaults: the predictive policy and a 60 N thrust limit. `tturt config check FILE`",
        "validates a file as the daemon does; `tturt config migrate OLD.toml` converts a",
        "configuration of tturt 0.1 (TOML).",
        "",
        _table(_node.describe_controller_config()),
        "",
    ])
