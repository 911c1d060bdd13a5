"""Signed messages (HMAC-SHA256 trailer after MAVLink 2's signing): the trailer against
Python's own hmac, each kind of refusal, the key file's checks, 10,000 forgeries against
the controller's logic, and both daemons over real LCM with a key."""
from __future__ import annotations

import hashlib
import hmac
import os
import random
import re
import secrets
import struct
import time

import numpy as np
import pytest

from tturt import _core, _node, msgs
from tturt.model.scenarios import SCENARIOS

from lcm_helpers import Bus, start, stop, unique_url
from cli_helpers import tturt_cli

pytestmark = pytest.mark.skipif(not _node.SIGNING_AVAILABLE, reason="built without OpenSSL's libcrypto")

WALL = 1_765_000_000_000_000  # us, an arbitrary wall-clock time
STATE = "TTURT_STATE"
SIM = SCENARIOS["simulation"]


def write_key(path, hex_key=None, mode=0o600):
    hex_key = hex_key or secrets.token_hex(32)
    fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, mode)
    with os.fdopen(fd, "w") as f:
        f.write(f"# a tturt signing key\n{hex_key}\n")
    os.chmod(path, mode)
    return hex_key


@pytest.fixture
def key(tmp_path):
    path = tmp_path / "tturt.key"
    return str(path), write_key(path)


def state(utime, eta=SIM.eta0):
    return _node.encode_vehicle_state(utime, np.asarray(eta, float), np.zeros(6), 0.0)


def test_the_trailer_is_an_hmac_sha256_that_pythons_hmac_reproduces(key):
    path, hex_key = key
    link = _node.SignedLink(path, link_id=7)
    payload = state(42)
    sealed = link.seal(STATE, payload, WALL)
    assert sealed[:len(payload)] == payload and len(sealed) == len(payload) + _node.SIGNATURE_BYTES
    magic, link_id, timestamp, mac = struct.unpack(">4sBQ32s", sealed[len(payload):])
    assert (magic, link_id, timestamp) == (b"TSG1", 7, WALL)
    body = (b"tturt message signature v1\0" + struct.pack(">I", len(STATE)) + STATE.encode() + payload
            + bytes([7]) + struct.pack(">Q", WALL))
    assert mac == hmac.new(bytes.fromhex(hex_key), body, hashlib.sha256).digest()
    # The same message decodes in tools that know nothing of signatures (lcm-spy, logs).
    assert msgs.vehicle_state_t.decode(sealed).utime == 42


def test_each_kind_of_bad_message_is_refused_and_counted(key, tmp_path):
    path, _ = key
    sender, receiver = _node.SignedLink(path, link_id=1), _node.SignedLink(path)
    other = tmp_path / "other.key"
    write_key(other)
    stranger = _node.SignedLink(str(other), link_id=1)
    good = sender.seal(STATE, state(1), WALL)
    tampered = bytearray(good)
    tampered[20] ^= 0x01  # one bit of the pose
    late_stamp = bytearray(good)
    late_stamp[-33] ^= 0x01  # one bit of the timestamp
    cases = [
        (state(2), "unsigned"),
        (good[:-1], "unsigned"),  # truncated: no trailer where one should end
        (b"", "unsigned"),
        (bytes(tampered), "bad_signature"),
        (bytes(late_stamp), "bad_signature"),
        (stranger.seal(STATE, state(3), WALL), "bad_signature"),
    ]
    for data, verdict in cases:
        assert receiver.open(STATE, data, WALL)[0] == verdict
    assert receiver.open("TTURT_SETPOINT", good, WALL) == ("bad_signature", None)  # another channel
    assert receiver.open(STATE, good, WALL + 1000) == ("accepted", state(1))
    assert receiver.open(STATE, good, WALL + 2000)[0] == "replayed"
    recorded = _node.SignedLink(path, link_id=3).seal(STATE, state(5), WALL - 10_000_000)  # captured 10 s ago
    assert receiver.open(STATE, recorded, WALL)[0] == "old"
    ahead = _node.SignedLink(path, link_id=2).seal(STATE, state(6), WALL + 600_000)
    assert receiver.open(STATE, ahead, WALL)[0] == "old"  # 0.6 s ahead of this host's clock
    assert receiver.counts == {"accepted": 1, "unsigned": 3, "bad_signature": 4, "replayed": 1, "old": 2}


def test_replay_windows_are_per_channel_and_link_and_senders_never_step_back(key):
    path, _ = key
    a, b, receiver = _node.SignedLink(path, link_id=1), _node.SignedLink(path, link_id=2), _node.SignedLink(path)
    first_b = b.seal(STATE, state(1), WALL + 10)
    assert receiver.open(STATE, a.seal(STATE, state(2), WALL + 20), WALL)[0] == "accepted"
    assert receiver.open(STATE, first_b, WALL)[0] == "accepted"  # older, but another link
    assert receiver.open("OTHER", a.seal("OTHER", state(3), WALL + 15), WALL)[0] == "accepted"
    # The wall clock steps back 0.1 s: the sender's timestamps still increase.
    stamps = [struct.unpack(">Q", a.seal(STATE, state(9), wall)[-40:-32])[0] for wall in (WALL + 30, WALL - 100_000)]
    assert stamps[1] == stamps[0] + 1


@pytest.mark.parametrize("content, mode, message", [
    (None, 0o644, "other users may read or change it (mode 644): chmod 600"),
    ("abc", 0o600, "expected one key of 64 hex digits (32 bytes), got 3 digits"),
    ("zz" * 32, 0o600, "expected hexadecimal digits only"),
    ("00" * 32, 0o600, "an all-zero key is no secret"),
    (secrets.token_hex(32) * 2, 0o600, "expected one key of 64 hex digits (32 bytes), got 128 digits"),
])
def test_a_bad_key_file_is_refused_naming_the_file(tmp_path, content, mode, message):
    path = tmp_path / "k"
    write_key(path, content, mode)
    with pytest.raises(ValueError, match="signing.key_file: .*k: " + re.escape(message)):
        _node.SignedLink(str(path))
    with pytest.raises(ValueError, match="cannot read: "):
        _node.SignedLink(str(tmp_path / "missing.key"))


def test_the_config_finds_its_key_beside_it_and_checks_the_link_id(tmp_path, key):
    path, _ = key
    (tmp_path / "controller.yaml").write_text("signing:\n  key_file: tturt.key\n  link_id: 3\n")
    config = _node.load_controller_config(str(tmp_path / "controller.yaml"), None)
    assert f"key_file: {path}" in _node.format_controller_config(config)
    with pytest.raises(ValueError, match="signing.link_id: must be 0 to 255, got 256"):
        _node.parse_controller_config("signing:\n  link_id: 256\n")
    with pytest.raises(ValueError, match="signing.max_age: must be > 0"):
        _node.parse_controller_config("signing:\n  max_age: 0\n")


def signed_node(path):
    text = f"signing:\n  key_file: {path}\n"
    return _node.ControllerNode(_node.parse_controller_config(text), 1)


def deliver(node, channel, data, now_us, wall_us):
    """What the daemon's shell does with a packet: authenticate, then hand it over."""
    message = node.authenticate(channel, data, wall_us)
    if message is not None:
        {"TTURT_STATE": node.on_state_packet, "TTURT_SETPOINT": node.on_setpoint_packet,
         "TTURT_THRUST": node.on_thrust_packet}[channel](message, now_us)


def test_ten_thousand_forged_or_replayed_messages_none_accepted(key, tmp_path):
    """The target: 0 of 10,000 forged or replayed messages accepted, while the genuine
    stream keeps the controller active. The attacker has captured genuine traffic."""
    path, _ = key
    other = tmp_path / "other.key"
    write_key(other)
    nav, ground = _node.SignedLink(path, link_id=1), _node.SignedLink(path, link_id=2)
    wrong = _node.SignedLink(str(other), link_id=1)
    node = signed_node(path)
    rng = random.Random(5)
    far = np.array([9.0, 9.0, 40.0, 0.0, 0.0, 1.0])
    captured = []
    genuine = 0
    t0 = 1_000_000
    deliver(node, "TTURT_SETPOINT", ground.seal("TTURT_SETPOINT", _node.encode_setpoint(1, SIM.eta_d), WALL), t0, WALL)
    forged = 0
    for k in range(1000):  # 10 s at 100 Hz
        now, wall = t0 + k * 10_000, WALL + k * 10_000
        packet = nav.seal(STATE, state(now), wall)
        captured.append(packet)
        deliver(node, STATE, packet, now, wall)
        genuine += 1
        for _ in range(10):
            kind = rng.randrange(7)
            if kind == 0:  # a captured genuine state, replayed
                data, channel = rng.choice(captured), STATE
            elif kind == 1:  # unsigned
                data, channel = state(now + 1, far), STATE
            elif kind == 2:  # signed with another key
                data, channel = wrong.seal(STATE, state(now + 1, far), wall), STATE
            elif kind == 3:  # random bytes ending in a plausible trailer
                body = rng.randbytes(rng.randrange(0, 200))
                data, channel = body + b"TSG1" + rng.randbytes(41), rng.choice([STATE, "TTURT_SETPOINT"])
            elif kind == 4:  # a genuine state, re-labelled as a set point
                data, channel = packet, "TTURT_SETPOINT"
            elif kind == 5:  # a forged set point and a forged second controller
                data = _node.encode_setpoint(now, far) if rng.random() < 0.5 else \
                    _node.encode_thrust_command(now, now, np.full(4, 60.0), 0.0, _core.Configuration.HORIZONTAL, False, 30000, 99)
                channel = "TTURT_SETPOINT" if len(data) < 80 else "TTURT_THRUST"
            else:  # a genuine message with a bit flipped
                flipped = bytearray(packet)
                flipped[rng.randrange(len(flipped))] ^= 1 << rng.randrange(8)
                data, channel = bytes(flipped), STATE
            deliver(node, channel, data, now, wall)
            forged += 1
        command = msgs.thrust_command_t.decode(node.tick(now))
        assert command.state_utime in (0, now)  # computed from the genuine state of this tick, or none
    status = msgs.controller_status_t.decode(node.status(t0 + 10_000_000))
    assert forged == 10_000
    assert status.states_received == genuine and status.setpoints_received == 1
    refused = status.unsigned_messages + status.bad_signatures + status.replayed_messages + status.old_messages
    assert refused == forged
    assert status.active and status.foreign_commands == 0
    assert status.faults & msgs.controller_status_t.FAULT_UNAUTHENTICATED
    assert not status.faults & msgs.controller_status_t.FAULT_SECOND_CONTROLLER
    assert status.rejected_states == 0 and status.rejected_setpoints == 0  # nothing forged got that far
    # The fault flag is "since the last status": clear once nothing more is refused.
    deliver(node, STATE, nav.seal(STATE, state(t0 + 10_010_000), WALL + 10_010_000), t0 + 10_010_000, WALL + 10_010_000)
    assert not msgs.controller_status_t.decode(node.status(t0 + 10_010_000)).faults & \
        msgs.controller_status_t.FAULT_UNAUTHENTICATED


def test_an_unsigned_node_takes_packets_whole():
    node = _node.ControllerNode(_node.parse_controller_config(""), 1)
    assert node.authenticate(STATE, b"anything", WALL) == b"anything"


@pytest.mark.lcm
def test_a_daemon_refuses_a_bad_key_file_with_exit_2(tmp_path):
    path = tmp_path / "k"
    write_key(path, mode=0o640)
    for name, extra in (("tturt-controller", ["--no-realtime"]), ("tturt-sim", [])):
        process = start(name, "--key-file", str(path), "--lcm-url", unique_url(), *extra)
        output, _ = process.communicate(timeout=20)
        assert process.returncode == 2, output
        assert "chmod 600" in output and "Traceback" not in output


@pytest.mark.lcm
def test_signed_daemons_control_over_lcm_and_refuse_forgeries(key, tmp_path):
    """Both daemons in lockstep with a key: signed states and commands flow and the
    vehicle converges; unsigned and wrongly signed set points and thrust commands, sent
    while it runs, are refused and counted by both daemons."""
    path, _ = key
    other = tmp_path / "other.key"
    write_key(other)
    url = unique_url()
    bus = Bus(url)
    bus.listen("TTURT_STATUS", msgs.controller_status_t)
    bus.listen(STATE, msgs.vehicle_state_t)
    controller = start("tturt-controller", "--lcm-url", url, "--lockstep", "--no-realtime", "--key-file", path)
    sim = None
    ground, wrong = _node.SignedLink(path, link_id=5), _node.SignedLink(str(other), link_id=5)
    try:
        def wall():
            return time.time_ns() // 1000

        assert bus.wait_for(lambda: controller.poll() is None and (
            bus.publish("TTURT_SETPOINT", _node.encode_setpoint(1, SIM.eta_d)) or
            bus.publish("TTURT_SETPOINT", ground.seal("TTURT_SETPOINT", _node.encode_setpoint(1, SIM.eta_d), wall()))
            or any(s.setpoints_received for _, s in bus.received["TTURT_STATUS"])), timeout=20, step=0.2)
        sim = start("tturt-sim", "--lcm-url", url, "--lockstep", "--key-file", path, "--link-id", "1",
                    "--duration", "600")
        assert bus.wait_for(lambda: bus.received[STATE], timeout=20)
        sent = 0
        for k in range(20):  # spaced: LCM queues a few messages per channel
            far = _node.encode_setpoint(k + 2, np.array([9.0, 9.0, 40.0, 0, 0, 0]))
            push = _node.encode_thrust_command(0, 0, np.full(4, 300.0), 0.0, _core.Configuration.HORIZONTAL, False,
                                               100000, 7)
            bus.publish("TTURT_SETPOINT", far if k % 2 else wrong.seal("TTURT_SETPOINT", far, wall()))
            bus.publish("TTURT_THRUST", push if k % 2 else wrong.seal("TTURT_THRUST", push, wall()))
            sent += 1
            bus.pump(0.005)

        def statuses():
            return [s for _, s in bus.received["TTURT_STATUS"]]

        # The controller has refused them all; the sim, which hears the thrust channel in
        # the same order, has too once it has stepped on past them. Then 25 s of control.
        assert bus.wait_for(lambda: statuses()[-1].bad_signatures == sent, timeout=30)
        assert bus.wait_for(lambda: bus.received[STATE][-1][1].utime >= 25_000_000, timeout=60)
        code, output = stop(sim)
        assert code == 0, output
        assert f"refused by signature: {sent // 2} unsigned, {sent // 2} bad, 0 replayed, 0 old" in output
        bus.pump(0.3)
    finally:
        code, output = stop(controller)
        if sim is not None and sim.poll() is None:
            stop(sim)
    assert code == 0, output
    last = bus.received["TTURT_STATUS"][-1][1]
    assert last.states_received >= 2500 and last.rejected_states == 0
    assert last.setpoints_received >= 1  # the signed set point (sent until one was heard)
    # The forged set points and commands, and the unsigned first set points.
    assert last.bad_signatures == sent
    assert last.unsigned_messages >= sent
    assert last.foreign_commands == 0
    assert last.active and max(last.dimless) < 0.3  # converged: within 0.03 m and 3 deg of the set point


def test_tturt_key_new_writes_a_private_key_and_never_overwrites_one(tmp_path):
    path = tmp_path / "link.key"
    proc = tturt_cli("key", "new", str(path))
    assert proc.returncode == 0, proc.stderr
    assert path.stat().st_mode & 0o777 == 0o600
    digits = [line for line in path.read_text().splitlines() if not line.startswith("#")]
    assert len(digits) == 1 and len(bytes.fromhex(digits[0])) == 32
    assert _node.SignedLink(str(path)).enabled  # what the daemons read
    before = path.read_text()
    again = tturt_cli("key", "new", str(path))
    assert again.returncode == 2 and "never overwritten" in again.stderr and "Traceback" not in again.stderr
    assert path.read_text() == before
    missing = tturt_cli("key", "new", str(tmp_path / "no" / "such" / "k"))
    assert missing.returncode == 2 and "does not exist" in missing.stderr


@pytest.mark.lcm
def test_a_signed_lockstep_sil_is_the_unsigned_run_and_refuses_nothing_genuine(tmp_path):
    import json

    key = tmp_path / "link.key"
    assert tturt_cli("key", "new", str(key)).returncode == 0
    reports = {}
    for name, extra in (("signed", ["--key-file", str(key)]), ("unsigned", [])):
        out = tmp_path / f"{name}.json"
        proc = tturt_cli("sil", "--lockstep", "--duration", "30", "--quiet", "--json", str(out), *extra)
        assert proc.returncode == 0, proc.stderr
        reports[name] = json.loads(out.read_text())
    signed, unsigned = reports["signed"], reports["unsigned"]
    assert signed["signed"] and not unsigned["signed"]
    assert signed["refused_by_signature"] == {"unsigned": 0, "bad": 0, "replayed": 0, "old": 0}
    for key_ in ("final_max_dimless", "mean_error_norm", "switches", "converged"):
        assert signed[key_] == unsigned[key_], key_  # signing changes nothing of the run
    bad = tmp_path / "open.key"
    write_key(bad, mode=0o644)
    proc = tturt_cli("sil", "--lockstep", "--duration", "1", "--key-file", str(bad))
    assert proc.returncode == 2 and "chmod 600" in proc.stderr and "Traceback" not in proc.stderr


def test_config_check_reads_the_key_file_as_the_daemon_does(tmp_path):
    config = tmp_path / "controller.yaml"
    config.write_text("signing:\n  key_file: nokey.key\n")
    proc = tturt_cli("config", "check", str(config))
    assert proc.returncode == 2 and "nokey.key: cannot read: " in proc.stderr and "Traceback" not in proc.stderr
    write_key(tmp_path / "nokey.key")
    proc = tturt_cli("config", "check", str(config))
    assert proc.returncode == 0 and "signed with" in proc.stdout, proc.stderr


@pytest.mark.slow
def test_print_config_writes_a_key_path_that_works_from_anywhere(tmp_path):
    """--print-config used to write --key-file's path as given (relative to the current
    folder), which the written file then read relative to its own folder."""
    import subprocess

    from tturt.vehicle.daemons import executable

    write_key(tmp_path / "k1.key")
    (tmp_path / "etc").mkdir()
    printed = subprocess.run([str(executable("tturt-controller")), "--key-file", "k1.key", "--print-config"],
                             cwd=tmp_path, capture_output=True, text=True, timeout=30)
    assert printed.returncode == 0, printed.stderr
    (tmp_path / "etc" / "controller.yaml").write_text(printed.stdout)
    assert f"key_file: {tmp_path / 'k1.key'}" in printed.stdout
    check = tturt_cli("config", "check", str(tmp_path / "etc" / "controller.yaml"))
    assert check.returncode == 0, check.stderr
