"""Benchmark of the vehicle daemon: loop timing at 100 Hz and 1 kHz per switching policy,
compute per tick, and state-to-thrust latency over LCM loopback. A report, not a test
(exit 0). With the defaults (3 policies x 2 rates x 45 s, 20 s of latency) it takes
about 5 minutes.

1. Loop timing: a SIL run (tturt-sim + tturt-controller over udpm) per --policies and
   --rates for --seconds each, with --tilt-duration (default 2 s: the predictive policy's
   rollouts grow with T_tilt, about 1 ms of CPU per evaluation at 2 s, spread over
   max(1, round(rate / 100)) ticks); the controller's own status gives |wake-up - deadline|
   p50/p99/max, deadline misses and the compute time of each tick (controller math +
   encoding), p50/p99/max. A tick is late when its compute outruns the period.
2. Latency: this script plays the vehicle against tturt-controller at 1 kHz. It
   phase-locks to the controller's ticks (thrust_command_t.utime is the tick's time on
   the host's monotonic clock) and publishes each state --lead us before the next tick;
   the latency of a state is from its publication to the receipt of the thrust command
   that echoes its utime (thrust_command_t.state_utime): LCM both ways, the wait of at
   most --lead until the tick, the tick's compute.
"""
from __future__ import annotations

import argparse
import json
import os
import select
import signal
import subprocess
import sys
import time

import numpy as np

import measured  # tools/measured.py, beside this script
from tturt import msgs
from tturt.vehicle.daemons import LcmBus, executable
from tturt.vehicle.sil import SilOptions, run_sil

# The daemon's timing targets, at 1 kHz (compute: of the plain controller, the paper's rule).
TARGETS = {"period_error_p99_us": 100.0, "deadline_misses": 0, "compute_p99_us": 5.0, "latency_p99_us": 500.0}
POLICIES = ("paper", "rate-gate", "predictive")
RATES = (100.0, 1000.0)


def loop_timing(rate: float, seconds: float, url: str, policy: str, tilt_duration: float) -> dict:
    report = run_sil(SilOptions(duration=seconds, rate=rate, lcm_url=url, switching_policy=policy,
                                tilt_duration=tilt_duration))
    return {k: report[k] for k in ("switching_policy", "tilt_duration", "converged", "switches", "deadline_misses",
                                   "period_error_p50_us", "period_error_p99_us", "period_error_max_us",
                                   "compute_p50_us", "compute_p99_us", "compute_max_us", "controller_ticks")}


def latency(seconds: float, url: str, rate: float, lead_us: float, policy: str, key_file: str | None = None,
            tick_on_state: bool = False, spin_us: float = 0.0) -> dict:
    from tturt import _node

    lc = LcmBus(url)  # LCM's C++ API: no datagram crashes it
    # With a key: this script signs its states and set point as the vehicle's navigation
    # would, and the controller checks them and signs its commands.
    link = _node.SignedLink(key_file or "", link_id=9)

    def publish(channel, data):
        lc.publish(channel, data, link)

    received: dict[int, float] = {}
    ticks: list[int] = []

    def on_thrust(_, data):
        msg = msgs.thrust_command_t.decode(data)
        now = time.monotonic()
        ticks.append(msg.utime)
        if msg.state_utime:
            received.setdefault(msg.state_utime, now)

    lc.subscribe("TTURT_THRUST", on_thrust)
    try:  # the vehicle side is real-time too, or its own wake-up jitter is what gets measured
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(40))
    except (PermissionError, OSError):
        print("  (benchmark not permitted SCHED_FIFO: its own jitter is in the figures)")
    import tempfile

    config = tempfile.NamedTemporaryFile("w", suffix=".yaml", delete=False)
    config.write(f"loop:\n  tick_on_state: {str(tick_on_state).lower()}\n  spin_us: {spin_us!r}\n")
    config.close()
    controller = subprocess.Popen([str(executable("tturt-controller")), "--config", config.name,
                                   "--lcm-url", url, "--rate", str(rate),
                                   "--tilt-duration", "0", "--switching-policy", policy, "--quiet",
                                   *(["--key-file", key_file] if key_file else [])],
                                  stdout=subprocess.DEVNULL,
                                  stderr=subprocess.DEVNULL, start_new_session=True)
    sent: dict[int, float] = {}
    try:
        sp = msgs.setpoint_t()
        sp.eta_d = [0.0, 0.0, 0.05, 0.0, 0.0, 0.0]
        state = msgs.vehicle_state_t()
        state.eta, state.nu = [0.0] * 6, [0.0] * 6
        period_us = 1e6 / rate
        deadline = time.monotonic() + 10.0
        while not ticks and time.monotonic() < deadline:
            if select.select([lc.fileno()], [], [], 0.05)[0]:
                lc.handle_timeout(0)
        if not ticks:
            raise RuntimeError("no thrust command from tturt-controller")
        publish("TTURT_SETPOINT", sp.encode())
        end = time.monotonic() + seconds
        target = time.monotonic()
        while time.monotonic() < end:
            if tick_on_state:  # the controller ticks on each state: states at the rate, any phase
                target += period_us / 1e6
            else:  # the next tick after the newest one heard, on the shared monotonic clock
                last_tick = ticks[-1] / 1e6
                target = last_tick + period_us / 1e6 - lead_us / 1e6
            while target < time.monotonic():
                target += period_us / 1e6
            while (wait := target - time.monotonic()) > 0:
                if select.select([lc.fileno()], [], [], wait)[0]:
                    lc.handle_timeout(0)
            state.utime = int(time.monotonic() * 1e6)
            sent[state.utime] = time.monotonic()
            publish("TTURT_STATE", state.encode())
            # Hear the answer (and the ticks) for about one period before the next state.
            hear_until = time.monotonic() + 0.6 * period_us / 1e6
            while (wait := hear_until - time.monotonic()) > 0:
                if select.select([lc.fileno()], [], [], wait)[0]:
                    lc.handle_timeout(0)
    finally:
        controller.send_signal(signal.SIGTERM)
        controller.wait(10)
        os.unlink(config.name)
        try:
            os.sched_setscheduler(0, os.SCHED_OTHER, os.sched_param(0))
        except OSError:
            pass
    values = np.array([(received[u] - t) * 1e6 for u, t in sent.items() if u in received])
    lost = len(sent) - len(values)
    return {"switching_policy": policy, "signed": bool(key_file), "tick_on_state": tick_on_state, "spin_us": spin_us,
            "states": len(sent), "answered": len(values), "unanswered": lost,
            "lead_us": lead_us,
            "latency_p50_us": float(np.percentile(values, 50)), "latency_p99_us": float(np.percentile(values, 99)),
            "latency_max_us": float(values.max())}


def main(argv=None) -> int:
    from tturt.model.names import SWITCHING_POLICIES

    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--seconds", type=float, default=45.0, help="per loop-timing run (default: 45)")
    parser.add_argument("--policies", nargs="+", choices=list(SWITCHING_POLICIES), default=list(POLICIES),
                        metavar="NAME", help="switching policies (default: %(default)s)")
    parser.add_argument("--rates", nargs="+", type=float, default=list(RATES), metavar="HZ",
                        help="controller rates (default: %(default)s)")
    parser.add_argument("--tilt-duration", type=float, default=2.0, help="s, of the SIL runs (default: 2)")
    parser.add_argument("--latency-seconds", type=float, default=20.0, help="0: no latency run (default: 20)")
    parser.add_argument("--latency-policy", choices=list(SWITCHING_POLICIES), default="predictive", metavar="NAME",
                        help="switching policy of the latency run (default: %(default)s)")
    parser.add_argument("--lead", type=float, default=200.0, help="us before the tick a state is sent")
    parser.add_argument("--lcm-url", default="udpm://239.255.76.67:7671?ttl=0")
    parser.add_argument("--spin-us", type=float, default=0.0,
                        help="the latency run's controller loop.spin_us (default: 0)")
    parser.add_argument("--tick-on-state", action="store_true",
                        help="the latency run's controller ticks on each state (loop.tick_on_state)")
    parser.add_argument("--key-file", metavar="FILE",
                        help="sign the latency run's messages with this key (tturt-controller --key-file)")
    parser.add_argument("--json", metavar="FILE")
    parser.add_argument("--write-docs", action="store_true",
                        help="also write the per-policy table of docs/timing.md (docs/measured/timing-policies.md)")
    args = parser.parse_args(argv)

    results = {"loop": []}
    checks = []
    for policy in args.policies:
        for rate in args.rates:
            print(f"{policy} at {rate:g} Hz, T_tilt {args.tilt_duration:g} s, for {args.seconds:g} s (SIL) ...",
                  flush=True)
            r = loop_timing(rate, args.seconds, args.lcm_url, policy, args.tilt_duration)
            r["rate"] = rate
            results["loop"].append(r)
            print(f"  compute p50 {r['compute_p50_us']:.2f} us, p99 {r['compute_p99_us']:.2f} us, "
                  f"max {r['compute_max_us']:.0f} us; deadline misses {r['deadline_misses']}; "
                  f"period error p50 {r['period_error_p50_us']:.0f} us, p99 {r['period_error_p99_us']:.0f} us, "
                  f"max {r['period_error_max_us']:.0f} us; {r['controller_ticks']} ticks, {r['switches']} switches, "
                  f"{'converged' if r['converged'] else 'not converged'}", flush=True)
            period_us = 1e6 / rate
            checks.append((f"{policy} {rate:g} Hz: compute max < period ({period_us:g} us)", r["compute_max_us"],
                           r["compute_max_us"] < period_us))
            checks.append((f"{policy} {rate:g} Hz: {TARGETS['deadline_misses']} deadline misses",
                           r["deadline_misses"], r["deadline_misses"] <= TARGETS["deadline_misses"]))
            if rate == 1000.0:
                checks.append((f"{policy} 1 kHz: period error p99 < {TARGETS['period_error_p99_us']:g} us",
                               r["period_error_p99_us"], r["period_error_p99_us"] < TARGETS["period_error_p99_us"]))
                if policy == "paper":
                    checks.append((f"paper 1 kHz: compute p99 < {TARGETS['compute_p99_us']:g} us",
                                   r["compute_p99_us"], r["compute_p99_us"] < TARGETS["compute_p99_us"]))
    if args.latency_seconds > 0:
        print(f"state-to-thrust latency at 1 kHz ({args.latency_policy}) for {args.latency_seconds:g} s, states "
              f"{args.lead:g} us before each tick ...", flush=True)
        results["latency"] = lat = latency(args.latency_seconds, args.lcm_url, 1000.0, args.lead,
                                           args.latency_policy, args.key_file, args.tick_on_state, args.spin_us)
        print(f"  p50 {lat['latency_p50_us']:.0f} us, p99 {lat['latency_p99_us']:.0f} us, "
              f"max {lat['latency_max_us']:.0f} us ({lat['answered']} of {lat['states']} states answered)")
        checks.append((f"state-to-thrust latency p99 < {TARGETS['latency_p99_us']:g} us", lat["latency_p99_us"],
                       lat["latency_p99_us"] < TARGETS["latency_p99_us"]))

    print()
    print(f"  {'policy':12s} {'rate':>6s} {'compute p50':>12s} {'p99':>9s} {'max':>9s} {'misses':>7s} "
          f"{'period err p99':>15s}  converged")
    for r in results["loop"]:
        print(f"  {r['switching_policy']:12s} {r['rate']:6g} {r['compute_p50_us']:9.2f} us {r['compute_p99_us']:6.1f} us "
              f"{r['compute_max_us']:6.0f} us {r['deadline_misses']:7d} {r['period_error_p99_us']:12.0f} us  "
              f"{'yes' if r['converged'] else 'no'}")
    print()
    for name, value, ok in checks:
        print(f"  {name:52s} {value:10.2f}   [{'PASS' if ok else 'MISS'}]")
    if args.json:
        with open(args.json, "w") as f:
            json.dump(results, f, indent=2)
        print(f"wrote {args.json}")
    if args.write_docs:
        lines = [f"{args.seconds:g} s SIL per policy and rate, T_tilt {args.tilt_duration:g} s:", "",
                 "| policy | rate | compute p50 / p99 / max | deadline misses | period error p99 |",
                 "|---|---|---|---|---|"]
        lines += [f"| {r['switching_policy']} | {r['rate']:g} Hz | {r['compute_p50_us']:.1f} / {r['compute_p99_us']:.1f} / "
                  f"{r['compute_max_us']:.0f} us | {r['deadline_misses']} | {r['period_error_p99_us']:.0f} us |"
                  for r in results["loop"]]
        if "latency" in results:
            lat = results["latency"]
            lines += ["", f"State-to-thrust latency at 1 kHz ({args.latency_policy}, {args.latency_seconds:g} s): "
                          f"p50 {lat['latency_p50_us']:.0f} us, p99 {lat['latency_p99_us']:.0f} us, max "
                          f"{lat['latency_max_us']:.0f} us ({lat['answered']} of {lat['states']} states answered)."]
        measured.write("timing-policies", "\n".join(lines), argv)
    return 0


if __name__ == "__main__":
    sys.exit(main())
