"""Red-team check: an LCM fragment-header flood against a running tturt-controller.

Starts tturt-sim (the state source) and tturt-controller on a private loopback URL,
sends the paper's set point, lets the loop settle, then sends COUNT datagrams, each the
first fragment of a huge message that never completes (LCM allocates a reassembly buffer
per message), as fast as it can. It reports the controller's peak memory (VmHWM) and RSS,
and the longest gap between active thrust commands (ones computed from a state), against
the state timeout.

    python tools/flood.py [--count 20000] [--declared-mb 64] [--no-realtime] [--json out.json]

Traffic goes to 239.255.76.67 with ttl=0 (this host only). Exit 0 when under the targets
(peak RSS < 64 MB, no gap longer than the state timeout), 1 otherwise.
"""
from __future__ import annotations

import argparse
import json
import socket
import struct
import sys
import time
from pathlib import Path

from daemon_harness import daemons, memory_kb
from tturt import msgs

MAGIC_LONG = 0x4C433033  # "LC03": LCM's fragmented-message header


def fragment_header(seqno: int, declared: int, channel: bytes) -> bytes:
    """The first fragment of a message of `declared` bytes, of which nothing else comes."""
    return struct.pack(">IIIIHH", MAGIC_LONG, seqno, declared, 0, 0, max(2, declared // 65000)) + channel + b"\0" + b"x" * 40


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--count", type=int, default=20000, help="flood datagrams (default: %(default)s)")
    p.add_argument("--declared-mb", type=float, default=64.0, help="declared size of each message, MB")
    p.add_argument("--channel", default="TTURT_STATE", help="channel named in the fragments")
    p.add_argument("--no-realtime", action="store_true", help="controller without SCHED_FIFO and mlock")
    p.add_argument("--json", help="write the report here")
    args = p.parse_args(argv)

    active = []  # controller tick times (us) of active commands

    def on_thrust(channel, data):
        msg = msgs.thrust_command_t.decode(data)
        if msg.state_utime:
            active.append(msg.utime)

    with daemons(realtime=not args.no_realtime) as (url, lc, sim, ctl, publish_setpoint):
        group, port = url.split("//")[1].split("?")[0].split(":")
        lc.subscribe("TTURT_THRUST", on_thrust)

        def pump(seconds):
            end = time.monotonic() + seconds
            while time.monotonic() < end:
                publish_setpoint()
                lc.handle_timeout(20)

        pump(3.0)  # settle: active commands flowing
        before = memory_kb(ctl.pid)
        sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        sock.setsockopt(socket.IPPROTO_IP, socket.IP_MULTICAST_TTL, 0)
        declared = int(args.declared_mb * 2**20)
        start = time.monotonic()
        flood_start_us = int(start * 1e6)
        for i in range(args.count):
            sock.sendto(fragment_header(0x7F000000 + i, declared, args.channel.encode()), (group, int(port)))
            if i % 500 == 0:
                lc.handle_timeout(0)
        flood_seconds = time.monotonic() - start
        pump(3.0)  # what the flood left behind
        end_us = int(time.monotonic() * 1e6)
        after = memory_kb(ctl.pid)
    # Controller tick times share this host's monotonic clock: the stretches without an
    # active command from just before the flood to the end of the observation.
    during = [t for t in active if t >= flood_start_us - 200_000]
    edges = [flood_start_us - 200_000, *during, end_us]
    gaps = [(b - a) / 1e3 for a, b in zip(edges, edges[1:])]
    report = {
        "count": args.count, "declared_mb": args.declared_mb, "flood_s": round(flood_seconds, 3),
        "realtime": not args.no_realtime, "rss_before_mb": before.get("VmRSS", 0) / 1024,
        "peak_rss_mb": after.get("VmHWM", 0) / 1024, "rss_after_mb": after.get("VmRSS", 0) / 1024,
        "locked_mb": after.get("VmLck", 0) / 1024, "active_commands": len(during),
        "longest_gap_ms": max(gaps) if gaps else float("inf"), "state_timeout_ms": 100.0,
    }
    print(json.dumps(report, indent=2))
    if args.json:
        Path(args.json).write_text(json.dumps(report, indent=2))
    ok = report["peak_rss_mb"] < 64 and report["longest_gap_ms"] <= report["state_timeout_ms"]
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
