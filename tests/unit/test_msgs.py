"""LCM message round trips: Python (tturt.msgs) and the C++ translators agree both ways."""
import math
import re
from pathlib import Path

import numpy as np
import pytest

import tturt
from tturt import _node, msgs

RNG = np.random.default_rng(7)
ROOT = Path(__file__).resolve().parents[2]


MESSAGE_TYPES = ("vehicle_state_t", "setpoint_t", "thrust_command_t", "controller_status_t", "rollouts_t")
#: LCM type -> a random value of it at its extremes' scale (every bit of the field used).
DRAW = {"double": lambda: float(RNG.normal() * 1e3), "boolean": lambda: bool(RNG.integers(2)),
        "int8_t": lambda: int(RNG.integers(-128, 128)), "int32_t": lambda: int(RNG.integers(-2**31, 2**31)),
        "int64_t": lambda: int(RNG.integers(-2**63, 2**63))}


@pytest.mark.parametrize("name", MESSAGE_TYPES)
def test_every_field_of_every_type_survives_a_python_round_trip(name):
    """Each field set to a random value of its type and size: decode(encode(m)) is m."""
    kind = getattr(msgs, name)
    message = kind()
    for field, typename, dims in zip(kind.__slots__, kind.__typenames__, kind.__dimensions__):
        value = [DRAW[typename]() for _ in range(dims[0])] if dims and isinstance(dims[0], int) else DRAW[typename]()
        setattr(message, field, value)
    for field, typename, dims in zip(kind.__slots__, kind.__typenames__, kind.__dimensions__):
        if dims and isinstance(dims[0], str):  # a variable length: its count field says how many
            length = int(RNG.integers(1, 20))
            setattr(message, dims[0], length)
            setattr(message, field, [DRAW[typename]() for _ in range(length)])
    back = kind.decode(message.encode())
    for field in kind.__slots__:
        got, sent = getattr(back, field), getattr(message, field)
        assert (list(got) if isinstance(sent, list) else got) == sent, field


def test_the_message_types_are_all_tested():
    on_disk = sorted(p.stem for p in (ROOT / "lcmtypes").glob("*.lcm"))
    assert sorted(MESSAGE_TYPES) == on_disk


def test_python_round_trip_of_every_type():
    state = msgs.vehicle_state_t()
    state.utime, state.eta, state.nu, state.alpha = 123, list(RNG.normal(size=6)), list(RNG.normal(size=6)), 0.5
    back = msgs.vehicle_state_t.decode(state.encode())
    assert back.utime == 123 and list(back.eta) == state.eta and list(back.nu) == state.nu and back.alpha == 0.5

    status = msgs.controller_status_t()
    status.mode = msgs.controller_status_t.MODE_FAULT
    status.faults = msgs.controller_status_t.FAULT_STATE_STALE | msgs.controller_status_t.FAULT_BAD_INPUT
    status.dimless = [0.5] * 6
    back = msgs.controller_status_t.decode(status.encode())
    assert back.mode == 2 and back.faults == 12 and list(back.dimless) == [0.5] * 6


def test_state_cpp_and_python_agree_both_ways():
    eta, nu = RNG.normal(size=6), RNG.normal(size=6)
    data = _node.encode_vehicle_state(42, eta, nu, 1.25)
    msg = msgs.vehicle_state_t.decode(data)
    assert msg.utime == 42 and msg.alpha == 1.25
    np.testing.assert_array_equal(msg.eta, eta)
    np.testing.assert_array_equal(msg.nu, nu)
    utime, eta2, nu2, alpha = _node.decode_vehicle_state(msg.encode())
    assert utime == 42 and alpha == 1.25
    np.testing.assert_array_equal(eta2, eta)
    np.testing.assert_array_equal(nu2, nu)


def test_setpoint_and_thrust_cpp_and_python_agree():
    eta_d = RNG.normal(size=6)
    msg = msgs.setpoint_t.decode(_node.encode_setpoint(7, eta_d))
    np.testing.assert_array_equal(msg.eta_d, eta_d)
    assert _node.decode_setpoint(msg.encode())[0] == 7

    thrust = np.array([1.5, -2.0, 3.25, -4.0])
    data = _node.encode_thrust_command(9, 8, thrust, math.pi / 2, tturt.Configuration.VERTICAL, True)
    msg = msgs.thrust_command_t.decode(data)
    assert (msg.utime, msg.state_utime, msg.alpha_command, msg.configuration, msg.tilting) == (
        9, 8, math.pi / 2, msgs.thrust_command_t.CONFIGURATION_VERTICAL, True)
    np.testing.assert_array_equal(msg.thrust, thrust)
    utime, state_utime, thrust2, alpha, configuration, tilting = _node.decode_thrust_command(msg.encode())
    assert configuration == tturt.Configuration.VERTICAL and tilting and state_utime == 8
    np.testing.assert_array_equal(thrust2, thrust)


@pytest.mark.parametrize("mangle", [
    lambda b: b[:-1],                      # truncated
    lambda b: b + b"\x00",                 # trailing garbage
    lambda b: b"\xff" * 8 + b[8:],         # wrong fingerprint
    lambda b: b"",                         # empty
])
def test_cpp_decoding_is_strict(mangle):
    good = _node.encode_vehicle_state(1, np.zeros(6), np.zeros(6), 0.0)
    with pytest.raises(ValueError, match="vehicle_state_t"):
        _node.decode_vehicle_state(mangle(good))


def test_a_thrust_command_is_not_a_state():
    data = _node.encode_thrust_command(1, 0, np.zeros(4), 0.0, tturt.Configuration.HORIZONTAL, False)
    with pytest.raises(ValueError):
        _node.decode_vehicle_state(data)


@pytest.mark.slow
def test_lcm_spy_gets_the_java_types_when_a_jdk_built_them():
    import shutil
    import subprocess

    from tturt.vehicle.daemons import message_jar

    jar = message_jar()
    if jar is None:
        assert shutil.which("javac") is None, "a JDK is present but tturt_msgs.jar was not built"
        pytest.skip("no JDK on this host (javac not found): tturt_msgs.jar is not built, nothing to check")
    import lcm
    from pathlib import Path

    lcm_jar = Path(lcm.__file__).resolve().parent.parent / "share" / "java" / "lcm.jar"
    javap = shutil.which("javap")
    assert javap is not None
    for name in ("vehicle_state_t", "setpoint_t", "thrust_command_t", "controller_status_t"):
        out = subprocess.run([javap, "-constants", "-cp", f"{lcm_jar}:{jar}", f"tturt.msgs.{name}"],
                             capture_output=True, text=True, timeout=60)
        assert out.returncode == 0, out.stderr
        assert "implements lcm.lcm.LCMEncodable" in out.stdout
        # Same definition as the Python type: fingerprint = base rotated left by one bit.
        base = int(re.search(r"LCM_FINGERPRINT_BASE = (-?\d+)l;", out.stdout).group(1)) & (2**64 - 1)
        fingerprint = ((base << 1) | (base >> 63)) & (2**64 - 1)
        python_type = getattr(msgs, name)
        assert fingerprint.to_bytes(8, "big") == python_type._get_packed_fingerprint()


@pytest.mark.parametrize("count", [2**31 - 1, -1, 4])
def test_a_rollouts_message_whose_count_lies_is_refused_not_allocated(count):
    """rollouts_t carries its paths' lengths: a forged count (huge, negative, or more than
    the bytes hold) is a ValueError from the readers' decode, never a huge allocation."""
    from tturt.vehicle.lcmlog import decode

    m = msgs.rollouts_t()
    m.n_switch_now, m.switch_now_path = 3, [1.0, 2.0, 3.0]
    data = bytearray(m.encode())
    offset = data.index((3).to_bytes(4, "big", signed=True), 8 + 8 * 3 + 8 + 4 + 16 + 1)
    data[offset:offset + 4] = count.to_bytes(4, "big", signed=True)
    with pytest.raises(ValueError, match="not a rollouts_t"):
        decode(msgs.rollouts_t, bytes(data))
