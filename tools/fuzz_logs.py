"""Damaged LCM logs against the log tools: no tool may die by a signal or raise anything
but a one-line ValueError (docs/testing.md).

Generates `--logs` damaged copies of a small log (written with lcm.EventLog: byte flips,
cuts, insertions and header lengths set to extremes such as 0x7FFFFFFF and -2^31), reads
each with tturt's reader in this process (read_log, as log metrics, log plot and replay
do), and runs `--cli` of them through `tturt log metrics` and `tturt replay` as processes,
counting exit codes. Exit 0 when nothing died and nothing else was raised.

    python tools/fuzz_logs.py [--logs 10000] [--cli 50] [--seed 1]
"""
from __future__ import annotations

import argparse
import struct
import subprocess
import sys
import tempfile
import time
import warnings
from collections import Counter
from pathlib import Path

import lcm
import numpy as np

from tturt import _node
from tturt.model.checks import InputWarning
from tturt.vehicle.lcmlog import CHANNELS, read_log

EXTREMES = (0x7FFFFFFF, 0x7FFFFFFE, -(2 ** 31), -1)


def source_log(path: Path) -> bytes:
    """A small lockstep-like run: a set point, then states each answered by a command."""
    from tturt import msgs

    log = lcm.EventLog(str(path), "w", overwrite=True)
    log.write_event(1_000_000, CHANNELS["setpoint"], _node.encode_setpoint(0, np.array([0, 0, 0.3, 0, 0, 0])))
    for i in range(20):
        utime = 10_000 * i
        state = _node.encode_vehicle_state(utime, np.array([0.1, 0, 0.2 + 0.001 * i, 0, 0, 0]), np.zeros(6), 0.0)
        log.write_event(1_000_100 + utime, CHANNELS["state"], state)
        command = msgs.thrust_command_t()
        command.utime, command.state_utime, command.thrust, command.valid_us, command.source = (
            utime, utime, [1.0, -1.0, 1.0, -1.0], 30_000, 5)
        log.write_event(1_000_200 + utime, CHANNELS["thrust"], command.encode())
    log.close()
    return path.read_bytes()


def damaged(blob: bytes, rng: np.random.Generator) -> bytes:
    out = bytearray(blob)
    for _ in range(rng.integers(1, 5)):
        at = int(rng.integers(0, len(out) + 1))
        kind = rng.integers(0, 4)
        if kind == 0:
            out[at:at + 1] = bytes([int(rng.integers(0, 256))])
        elif kind == 1:
            del out[at:at + int(rng.integers(1, 64))]
        elif kind == 2:
            out[at:at] = rng.bytes(int(rng.integers(1, 16)))
        else:
            out[at:at + 4] = struct.pack(">i", EXTREMES[int(rng.integers(0, len(EXTREMES)))])
    return bytes(out)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--logs", type=int, default=10_000)
    ap.add_argument("--cli", type=int, default=50, help="of them also through the command line, as processes")
    ap.add_argument("--seed", type=int, default=1)
    args = ap.parse_args(argv)
    rng = np.random.default_rng(args.seed)
    outcomes, failures = Counter(), []
    start = time.perf_counter()
    with tempfile.TemporaryDirectory() as folder:
        folder = Path(folder)
        blob = source_log(folder / "source.lcm")
        config = folder / "controller.yaml"  # replay's controller: the daemon's defaults
        config.write_text(_node.format_controller_config(_node.default_controller_config()))
        path = folder / "damaged.lcm"
        for k in range(args.logs):
            path.write_bytes(damaged(blob, rng))
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", InputWarning)
                try:
                    read_log(path)
                    outcomes["read"] += 1
                except ValueError:
                    outcomes["refused (ValueError)"] += 1
                except Exception as exc:  # noqa: BLE001 - what this tool looks for
                    outcomes[f"raised {type(exc).__name__}"] += 1
                    failures.append((k, repr(exc)))
            if k < args.cli:
                for command in (["log", "metrics"], ["replay", "--controller-config", str(config)]):
                    proc = subprocess.run([sys.executable, "-m", "tturt.cli", *command, str(path)],
                                          capture_output=True, text=True, timeout=120)
                    outcomes[f"tturt {command[0]}: exit {proc.returncode}"] += 1
                    if proc.returncode < 0 or "Traceback" in proc.stderr:
                        failures.append((k, f"tturt {' '.join(command)}: {proc.returncode} {proc.stderr[-300:]}"))
    print(f"{args.logs} damaged logs (seed {args.seed}) in {time.perf_counter() - start:.0f} s:")
    for outcome, count in sorted(outcomes.items()):
        print(f"  {outcome}: {count}")
    for k, what in failures[:10]:
        print(f"  FAILED log {k}: {what}")
    print("no tool died by a signal and nothing but ValueError was raised" if not failures
          else f"{len(failures)} failures")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
