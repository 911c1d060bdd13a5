"""Software-in-the-loop: tturt-sim and tturt-controller as real processes over real
LCM, with lcm-logger on demand. Python only orchestrates: it starts the processes,
publishes the set point, listens to every channel, and stops what it started.
"""
from __future__ import annotations

import math
import select
import signal
import subprocess
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np

from . import _core
from .daemons import DEFAULT_LCM_URL, executable
from .lcmlog import CHANNELS
from .scenarios import SCENARIOS
from .simulation import ALLOWABLE_DIMLESS, CONVERGENCE_WINDOW, as_duration, choice, CONTROLLERS

STARTUP_TIMEOUT = 20.0  # s: generous for a loaded 2-core machine
STOP_TIMEOUT = 10.0


class SilError(RuntimeError):
    """A process failed to start, died, or did not stop; the message has its output."""


@dataclass
class SilOptions:
    duration: float = 30.0  #: s of closed loop after the set point is first sent
    tilt_duration: float = 0.6  #: s (controller and simulated servo)
    rate: float = 100.0  #: Hz, controller loop
    controller: str = "pdsmc"
    scenario: str = "simulation"
    lcm_url: str = DEFAULT_LCM_URL
    log: str | None = None  #: lcm-logger output file
    sensor_rate: float = 100.0  #: Hz, tturt-sim state messages
    realtime: bool = True  #: let tturt-controller ask for SCHED_FIFO
    extra_sim_args: list = field(default_factory=list)
    extra_controller_args: list = field(default_factory=list)

    def validate(self) -> None:
        as_duration("duration", self.duration, positive=True)
        as_duration("tilt_duration", self.tilt_duration)
        if not (1.0 <= float(self.rate) <= 2000.0):
            raise ValueError(f"rate must be in [1, 2000] Hz, got {self.rate!r}")
        choice("controller", self.controller, CONTROLLERS)
        choice("scenario", self.scenario, SCENARIOS)


class _Process:
    """A child process with its output in a file, stopped by a signal and reaped."""

    def __init__(self, name: str, argv: list[str], folder: Path):
        self.name = name
        self.output_path = folder / f"{name}.log"
        self._output = open(self.output_path, "w")
        self.popen = subprocess.Popen(argv, stdout=self._output, stderr=subprocess.STDOUT,
                                      stdin=subprocess.DEVNULL, start_new_session=True)

    def output(self) -> str:
        self._output.flush()
        return self.output_path.read_text(errors="replace")

    def alive(self) -> bool:
        return self.popen.poll() is None

    def stop(self, sig: int = signal.SIGTERM, timeout: float = STOP_TIMEOUT) -> int:
        if self.alive():
            self.popen.send_signal(sig)
            try:
                self.popen.wait(timeout)
            except subprocess.TimeoutExpired:
                self.popen.kill()
                self.popen.wait()
                self._output.close()
                raise SilError(f"{self.name} did not stop within {timeout} s of signal {sig}:\n{self.output()}")
        self._output.close()
        return self.popen.returncode


def open_lcm(url: str):
    import lcm

    try:
        return lcm.LCM(url)
    except RuntimeError as exc:
        raise SilError(f"cannot open LCM at {url!r} ({exc}). For udpm:// the host needs a multicast "
                       "route, e.g. as root: ip route add 224.0.0.0/4 dev lo") from exc


def run_sil(options: SilOptions, on_progress: Callable[[float], None] | None = None) -> dict:
    """Runs the scenario through the real daemons; returns the run's report (see README)."""
    from . import msgs

    options.validate()
    scenario = SCENARIOS[options.scenario]
    eta_d = np.asarray(scenario.eta_d, dtype=float)
    lc = open_lcm(options.lcm_url)
    counts = {name: 0 for name in CHANNELS.values()}
    states: list[tuple[float, np.ndarray]] = []
    last = {"status": None, "thrust": None}

    def counter(channel, data):
        counts[channel] = counts.get(channel, 0) + 1
        if channel == CHANNELS["state"]:
            msg = msgs.vehicle_state_t.decode(data)
            states.append((time.monotonic(), np.array(msg.eta)))
        elif channel == CHANNELS["status"]:
            last["status"] = msgs.controller_status_t.decode(data)
        elif channel == CHANNELS["thrust"]:
            last["thrust"] = msgs.thrust_command_t.decode(data)

    subscriptions = [lc.subscribe(channel, counter) for channel in CHANNELS.values()]

    def pump(seconds: float) -> None:
        """Handle messages for `seconds` without ever blocking past it."""
        end = time.monotonic() + seconds
        while (remaining := end - time.monotonic()) > 0:
            ready, _, _ = select.select([lc.fileno()], [], [], remaining)
            if ready:
                lc.handle_timeout(0)

    folder = Path(tempfile.mkdtemp(prefix="tturt-sil-"))
    processes: dict[str, _Process] = {}

    def fail(message: str) -> SilError:
        details = "\n".join(f"--- {p.name} ---\n{p.output()}" for p in processes.values())
        return SilError(f"{message}\n{details}")

    report: dict = {}
    try:
        if options.log:
            processes["lcm-logger"] = _Process("lcm-logger", [
                str(executable("lcm-logger")), "-f", "-q", f"--lcm-url={options.lcm_url}",
                str(Path(options.log).resolve())], folder)
        sim_args = [str(executable("tturt-sim")), "--lcm-url", options.lcm_url, "--quiet",
                    "--tilt-duration", repr(float(options.tilt_duration)),
                    "--sensor-rate", repr(float(options.sensor_rate)),
                    "--eta0", *[repr(float(v)) for v in scenario.eta0]]
        if "cg_offset" in scenario.options:
            sim_args += ["--cg-offset", *[repr(float(v)) for v in scenario.options["cg_offset"]]]
        processes["tturt-sim"] = _Process("tturt-sim", sim_args + list(options.extra_sim_args), folder)
        controller_args = [str(executable("tturt-controller")), "--lcm-url", options.lcm_url, "--quiet",
                           "--rate", repr(float(options.rate)), "--controller", options.controller,
                           "--tilt-duration", repr(float(options.tilt_duration))]
        if not options.realtime:
            controller_args.append("--no-realtime")
        processes["tturt-controller"] = _Process("tturt-controller",
                                                 controller_args + list(options.extra_controller_args), folder)

        # Both daemons up: states flowing and the controller's status heard.
        deadline = time.monotonic() + STARTUP_TIMEOUT
        while not (states and last["status"] is not None):
            if time.monotonic() > deadline:
                raise fail(f"no state and status within {STARTUP_TIMEOUT} s")
            for p in processes.values():
                if not p.alive():
                    raise fail(f"{p.name} exited with {p.popen.returncode} at start")
            pump(0.05)

        setpoint = msgs.setpoint_t()
        setpoint.eta_d = list(eta_d)
        start = time.monotonic()
        next_setpoint = start
        while (elapsed := time.monotonic() - start) < options.duration:
            if time.monotonic() >= next_setpoint:  # latched by the controller; resent for late joiners
                setpoint.utime = int(time.monotonic() * 1e6)
                lc.publish(CHANNELS["setpoint"], setpoint.encode())
                next_setpoint += 1.0
            for p in processes.values():
                if not p.alive():
                    raise fail(f"{p.name} died with {p.popen.returncode} at t = {elapsed:.1f} s")
            pump(min(0.1, max(0.0, options.duration - elapsed)))
            if on_progress is not None:
                on_progress(min(elapsed, options.duration))

        codes = {"tturt-controller": processes["tturt-controller"].stop(signal.SIGTERM)}
        pump(0.3)  # the controller's last zero-thrust command and status
        codes["tturt-sim"] = processes["tturt-sim"].stop(signal.SIGTERM)
        if "lcm-logger" in processes:
            codes["lcm-logger"] = processes["lcm-logger"].stop(signal.SIGINT)
        report = _report(options, eta_d, start, states, counts, last, codes)
    finally:
        for p in processes.values():
            try:
                p.stop(signal.SIGKILL, timeout=5.0)
            except SilError:
                pass
        for subscription in subscriptions:
            lc.unsubscribe(subscription)
    return report


def _report(options, eta_d, start, states, counts, last, codes) -> dict:
    reference = _core.SwitchingController(_core.ControllerParams(), _core.VehicleParams())
    times = np.array([t - start for t, _ in states])
    dimless = np.array([reference.dimensionless(_core.SwitchingController.error(eta, eta_d)) for _, eta in states])
    window = times >= options.duration - CONVERGENCE_WINDOW
    controlled = times >= 0.0
    status, thrust = last["status"], last["thrust"]
    return {
        "scenario": options.scenario,
        "controller": options.controller,
        "tilt_duration": options.tilt_duration,
        "rate": options.rate,
        "duration": options.duration,
        "lcm_url": options.lcm_url,
        "converged": bool(np.any(window) and np.max(dimless[window]) < ALLOWABLE_DIMLESS),
        "final_max_dimless": float(np.max(dimless[-1])),
        "mean_error_norm": float(np.mean(np.linalg.norm(dimless[controlled], axis=1))),
        "switches": int(status.switches),
        "deadline_misses": int(status.deadline_misses),
        "period_error_p50_us": float(status.period_error_p50_us),
        "period_error_p99_us": float(status.period_error_p99_us),
        "period_error_max_us": float(status.period_error_max_us),
        "compute_p50_us": float(status.compute_p50_us),
        "compute_p99_us": float(status.compute_p99_us),
        "compute_max_us": float(status.compute_max_us),
        "controller_ticks": int(status.ticks),
        "final_mode": int(status.mode),
        "final_thrust_zero": bool(thrust is not None and all(f == 0.0 for f in thrust.thrust)),
        "rejected": {"packets": int(status.rejected_packets), "states": int(status.rejected_states),
                     "setpoints": int(status.rejected_setpoints)},
        "messages": dict(counts),
        "exit_codes": codes,
        "log": options.log,
    }


def json_safe(report: dict) -> dict:
    return {k: (None if isinstance(v, float) and not math.isfinite(v) else v) for k, v in report.items()}


__all__ = ["SilError", "SilOptions", "run_sil", "json_safe"]
