"""A signed lockstep SIL under a flood of forged unsigned states reports what the quiet run
reports (docs/sil.md).

Runs the paper's scenario as a signed lockstep SIL twice, quiet and attacked. The attacker
listens to the SIL's bus and, after each state it hears, publishes a burst of forged
states (unsigned, stamped just after the plant's, another source) until COUNT are out.
It prints both reports' metrics and what the daemons and the harness refused.

    python tools/sil_flood.py [--count 60000] [--burst 250] [--duration 30] [--write-docs]

Exit 0 when the attacked report's metrics equal the quiet one's and every forged state was
refused; 1 otherwise.
"""
from __future__ import annotations

import argparse
import sys
import tempfile
import threading
import time
from pathlib import Path

import numpy as np

import measured
from tturt import _node, msgs
from tturt.vehicle.daemons import LcmBus
from tturt.vehicle.keys import new_key_file
from tturt.vehicle.sil import SilOptions, private_sil_url, run_sil

METRICS = ("converged", "final_max_dimless", "mean_error_norm", "switches", "states_in_run", "steady_offset")


def forged_state(utime: int) -> bytes:
    return _node.encode_vehicle_state(utime, np.array([1.0, 0, 0.5, 0, 0, 0]), np.zeros(6), 0.0, 12345)


def attacked_run(options: dict, count: int, burst: int) -> tuple[dict, int, float]:
    """The report under the flood, the forged states sent, and the seconds they took."""
    url = private_sil_url()
    bus, stop, sent, span = LcmBus(url), threading.Event(), [0], []

    def heard(channel, data):
        if sent[0] >= count:
            return
        utime = msgs.vehicle_state_t.decode(data).utime
        if not span:
            span.append(time.monotonic())
        for k in range(min(burst, count - sent[0])):
            bus.publish("TTURT_STATE", forged_state(utime + 1 + k))
        sent[0] += min(burst, count - sent[0])
        if sent[0] >= count:
            span.append(time.monotonic())

    bus.subscribe("TTURT_STATE", heard)

    def listen():
        while not stop.is_set():
            bus.handle_timeout(20)

    thread = threading.Thread(target=listen, daemon=True)
    thread.start()
    try:
        report = run_sil(SilOptions(lcm_url=url, **options))
    finally:
        stop.set()
        thread.join(5.0)
    return report, sent[0], (span[1] - span[0]) if len(span) == 2 else float("nan")


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--count", type=int, default=60000, help="forged states (default: %(default)s)")
    p.add_argument("--burst", type=int, default=250, help="forged states after each state heard")
    p.add_argument("--duration", type=float, default=30.0, help="simulated s (default: %(default)s)")
    p.add_argument("--write-docs", action="store_true", help="also write docs/measured/sil-flood-signed.md")
    args = p.parse_args(argv)
    name = "sil-flood-signed" if args.write_docs else None
    with tempfile.TemporaryDirectory() as folder, measured.recorded(name, sys.argv[1:]):
        key = str(new_key_file(Path(folder) / "sil.key"))
        options = dict(duration=args.duration, lockstep=True, realtime=False, key_file=key)
        start = time.monotonic()
        quiet = run_sil(SilOptions(lcm_url=private_sil_url(), **options))
        quiet_s = time.monotonic() - start
        start = time.monotonic()
        attacked, sent, flood_s = attacked_run(options, args.count, args.burst)
        attacked_s = time.monotonic() - start
        same = {k: attacked[k] == quiet[k] for k in METRICS}
        print(f"Signed lockstep SIL, the paper's scenario, {args.duration:g} s simulated; {sent:,} forged unsigned "
              f"states in bursts of {args.burst} after the plant's, sent over {flood_s:.1f} s.\n")
        print("| | quiet | attacked |\n|---|---|---|")
        def shown(value):
            return "[" + ", ".join(f"{v:.4g}" for v in value) + "]" if isinstance(value, list) else f"{value}"

        for k in METRICS:
            print(f"| {k} | {shown(quiet[k])} | {shown(attacked[k])} |")
        print(f"| refused by signature (harness) | {quiet['foreign']['refused_by_signature']:,} | "
              f"{attacked['foreign']['refused_by_signature']:,} |")
        print(f"| refused by the controller (unsigned) | {quiet['refused_by_signature']['unsigned']:,} | "
              f"{attacked['refused_by_signature']['unsigned']:,} |")
        print(f"| wall time | {quiet_s:.1f} s | {attacked_s:.1f} s |")
        print(f"| tainted | {quiet['tainted']} | {attacked['tainted']} |")
        ok = all(same.values()) and attacked["foreign"]["refused_by_signature"] >= sent
        print(f"\nEvery metric equal: {all(same.values())}; every forged state refused: "
              f"{attacked['foreign']['refused_by_signature'] >= sent}.")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
