"""The typed Python API of the compiled modules: stubs that match the build (mypy's
stubtest), a docstring on every bound class, function and field, and parameter structs
that print, compare, copy and pickle."""
from __future__ import annotations

import copy
import inspect
import pickle
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import tturt
from tturt import _bus, _core, _node

ROOT = Path(__file__).resolve().parents[2]


@pytest.mark.slow
def test_the_installed_package_is_typed_and_its_stubs_match_the_build(tmp_path):
    pytest.importorskip("mypy", reason="mypy comes with the test extra: pip install '.[test]'")
    package = Path(tturt.__file__).parent
    assert (package / "py.typed").exists()
    assert all((package / "_ext" / f"{name}.pyi").exists() for name in ("_core", "_node", "_bus"))
    result = subprocess.run([sys.executable, "-m", "mypy.stubtest", "tturt._ext._core", "tturt._ext._node",
                             "tturt._ext._bus",
                             "--allowlist",
                             str(ROOT / "tools" / "stubtest-allowlist.txt")],
                            cwd=tmp_path, capture_output=True, text=True, timeout=600)
    assert result.returncode == 0, (result.stdout + result.stderr)[-4000:] + \
        "\n(stale stubs? python tools/stubs.py, then reinstall)"


def _documented(doc: str | None, callable_: bool) -> bool:
    lines = [line for line in (doc or "").splitlines() if line.strip()]
    return len(lines) > (1 if callable_ else 0)  # pybind11 puts the signature first


def undocumented(module) -> list[str]:
    missing = []
    for name, obj in vars(module).items():
        if name.startswith("_"):
            continue
        if inspect.isclass(obj):
            if issubclass(obj, BaseException) or hasattr(obj, "__members__"):  # exceptions, enums
                if not (obj.__doc__ or "").strip() and not issubclass(obj, BaseException):
                    missing.append(name)
                continue
            if not (obj.__doc__ or "").strip():
                missing.append(name)
            for key, member in vars(obj).items():
                if key.startswith("_"):
                    continue
                if isinstance(member, property):
                    if not (member.__doc__ or "").strip():
                        missing.append(f"{name}.{key}")
                elif callable(member) or isinstance(member, staticmethod):
                    if not _documented(getattr(member, "__doc__", None), True):
                        missing.append(f"{name}.{key}()")
        elif callable(obj) and not _documented(obj.__doc__, True):
            missing.append(f"{name}()")
    return missing


@pytest.mark.parametrize("module", [_core, _node, _bus], ids=lambda m: m.__name__)
def test_every_bound_class_function_and_field_has_a_docstring(module):
    assert undocumented(module) == []


def policy(name="predictive", **options):
    p = _core.PolicyParams()
    p.kind = _core.policy_by_name(name)
    for key, value in options.items():
        p.set_option(key, value)
    return p


def plant():
    p = _core.PlantParams()
    p.vehicle.cg_offset = np.array([0.0, 0.0, 0.02])
    p.servo.tilt_duration = 1.7
    p.thrusters.max_thrust = 42.0
    return p


def controller():
    c = _core.ControllerParams()
    c.tilt_duration = 2.5
    c.control_period = 0.002  # not in its file: pickled all the same
    c.policy = policy(horizon=3.0)
    return c


@pytest.mark.parametrize("make", [plant, controller, lambda: policy("rate-gate", gate=0.2),
                                  lambda: _node.parse_controller_config("loop:\n  rate: 250\n"),
                                  _core.Scenario, _core.VehicleParams, _core.Gains])
def test_parameter_structs_pickle_copy_compare_and_print(make):
    value = make()
    for twin in (pickle.loads(pickle.dumps(value)), copy.copy(value), copy.deepcopy(value)):
        assert twin == value and twin is not value
    assert value != make.__class__ and value != 1  # another type: unequal, no exception
    text = repr(value)
    assert text.startswith(type(value).__name__ + "(") and text.endswith(")")


def test_what_pickling_keeps_is_what_differs():
    a, b = controller(), controller()
    b.control_period = 0.01
    assert a != b and pickle.loads(pickle.dumps(a)).control_period == 0.002
    p, q = plant(), plant()
    q.vehicle.mass = q.vehicle.mass * 1.1  # the vehicle, which the plant's file leaves out
    assert p != q and pickle.loads(pickle.dumps(q)) == q
    assert policy(horizon=3.0) != policy(horizon=4.0)
    assert "horizon=3" in repr(policy(horizon=3.0))
    config = _node.parse_controller_config("loop:\n  rate: 250\nsigning:\n  link_id: 7\n")
    assert pickle.loads(pickle.dumps(config)).signing["link_id"] == 7
    assert "rate=250" in repr(config)
