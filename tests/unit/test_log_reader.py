"""The LCM log reader (tturt.vehicle.lcmlog.read_events) parses the format itself: every
event header is checked against the bytes left before its event is taken, so no damaged
log reaches lcm's own reader (which overflows on a data length of 0x7FFFFFFF). Logs are
written with lcm.EventLog, the other implementation of the format."""
import struct
import warnings

import lcm
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from tturt import _node
from tturt.model.checks import InputWarning
from tturt.vehicle.lcmlog import CHANNELS, is_lcm_log, read_events, read_log

from cli_helpers import tturt_cli

HEADER = struct.Struct(">4sqqii")  # sync, event number, timestamp, channel length, data length
SYNC = b"\xed\xa1\xda\x01"


def state(utime: int) -> bytes:
    return _node.encode_vehicle_state(utime, np.array([0.0, 0, 0.1, 0, 0, 0]), np.zeros(6), 0.0)


def write_log(path, count: int = 6) -> list:
    """A small log of states and set points, written by lcm's own writer; its events."""
    log = lcm.EventLog(str(path), "w", overwrite=True)
    events = []
    for i in range(count):
        channel, data = (CHANNELS["state"], state(1000 * i)) if i % 3 else (CHANNELS["setpoint"], bytes(8 + i))
        log.write_event(1_000_000 + 1000 * i, channel, data)
        events.append((1_000_000 + 1000 * i, channel, data))
    log.close()
    return events


def header(length: int, channel: bytes = CHANNELS["state"].encode()) -> bytes:
    return HEADER.pack(SYNC, 99, 5, len(channel), length) + channel


def test_the_events_are_those_lcms_reader_reads(tmp_path):
    path = tmp_path / "a.lcm"
    events = write_log(path)
    assert list(read_events(path)) == events == [(e.timestamp, e.channel, e.data) for e in lcm.EventLog(str(path))]


@pytest.mark.parametrize("length", [0x7FFFFFFF, 0x7FFFFFFE, -(2 ** 31), -1, 1 << 20])
def test_a_header_whose_data_length_passes_the_end_is_damage_not_a_crash(tmp_path, length):
    path = tmp_path / "bad.lcm"
    events = write_log(path, 3)
    path.write_bytes(path.read_bytes() + header(length) + b"\x00" * 40)
    with pytest.warns(InputWarning, match=r"could not be read"):
        assert list(read_events(path)) == events


@pytest.mark.slow  # processes of their own
def test_the_477_byte_log_that_killed_every_log_tool_is_refused_in_one_line(tmp_path):
    # One event, then one header with a data length of exactly 0x7FFFFFFF: lcm 1.5.3's reader
    # died of it (SIGSEGV) in log plot, log export, log metrics and replay.
    path = tmp_path / "killer.lcm"
    write_log(path, 1)
    blob = path.read_bytes() + header(0x7FFFFFFF)
    path.write_bytes(blob + b"\x00" * (477 - len(blob)))
    assert path.stat().st_size == 477
    for argv in (("log", "metrics", path), ("replay", path)):
        proc = tturt_cli(*argv, timeout=60)
        assert proc.returncode in (0, 2, 3), (argv, proc.returncode, proc.stderr)  # never a signal
        assert "Traceback" not in proc.stderr and "could not be read" in proc.stderr, proc.stderr


def test_damage_in_the_middle_is_skipped_to_the_next_sound_header(tmp_path):
    path = tmp_path / "mid.lcm"
    events = write_log(path)
    blob = path.read_bytes()
    first = HEADER.size + len(events[0][1]) + len(events[0][2])
    # junk holding a sync word whose header is not sound (a channel of 0 bytes)
    path.write_bytes(blob[:first] + b"junk" + HEADER.pack(SYNC, 1, 2, 0, 4) + b"more" + blob[first:])
    with pytest.warns(InputWarning, match=r"\b36 of its \d+ bytes could not be read"):
        assert list(read_events(path)) == events


def test_channels_longer_than_lcms_or_not_utf8_are_damage(tmp_path):
    path = tmp_path / "names.lcm"
    events = write_log(path, 2)
    long = HEADER.pack(SYNC, 1, 2, 64, 1) + b"T" * 64 + b"x"
    latin = HEADER.pack(SYNC, 1, 2, 2, 1) + b"\xff\xfe" + b"x"
    path.write_bytes(path.read_bytes() + long + latin)
    with pytest.warns(InputWarning):
        assert list(read_events(path)) == events


def test_a_fifo_or_device_is_no_log_and_nothing_blocks(tmp_path):
    import os

    fifo = tmp_path / "fifo.lcm"
    os.mkfifo(fifo)
    zero = tmp_path / "zero.lcm"
    zero.symlink_to("/dev/zero")
    for path in (fifo, zero):
        assert not is_lcm_log(path)
        with pytest.raises(ValueError, match="not a regular file"):
            list(read_events(path))


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(edits=st.lists(st.tuples(st.sampled_from(["flip", "cut", "insert", "int"]), st.integers(0, 10_000),
                                st.binary(min_size=1, max_size=8)), min_size=1, max_size=4))
def test_no_damaged_log_raises_anything_but_a_value_error(tmp_path_factory, edits):
    folder = tmp_path_factory.mktemp("fuzz")
    path = folder / "f.lcm"
    write_log(path)
    blob = bytearray(path.read_bytes())
    for kind, at, data in edits:
        at %= len(blob) + 1
        if kind == "flip":
            blob[at:at + len(data)] = bytes(b ^ d for b, d in zip(blob[at:at + len(data)], data))
        elif kind == "cut":
            del blob[at:at + data[0]]
        elif kind == "insert":
            blob[at:at] = data
        else:  # a length field set to an extreme: where a header's lengths are
            blob[at:at + 4] = struct.pack(">i", [0x7FFFFFFF, -(2 ** 31), 0x7FFFFFFE, -1][data[0] % 4])
    path.write_bytes(bytes(blob))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", InputWarning)  # damage is told: that is not the point here
        try:
            events = list(read_events(path))
        except ValueError:
            return
        try:
            read_log(path)  # the decoders too: a ValueError naming the file at worst
        except ValueError:
            pass
    total = sum(HEADER.size + len(c.encode()) + len(d) for _, c, d in events)
    assert total <= len(blob) and all(0 < len(c.encode()) <= 63 for _, c, _ in events)
