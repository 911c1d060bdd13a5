"""Software-in-the-loop: tturt-sim and tturt-controller as real processes over real
LCM, with lcm-logger on demand. Python only orchestrates: it starts the processes,
publishes the set point, listens to every channel, and stops what it started, in the
order that leaves the thrusters off, however the run ends.
"""
from __future__ import annotations


import contextlib
import math
import re
import dataclasses
import ctypes
import select
import secrets
import signal
import subprocess
import tempfile
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np

from .._ext import _core
from .daemons import executable
from ..run import metrics
from .lcmlog import CHANNELS, RUN_CHANNEL, RUN_KIND
from ..run.runs import SIL_REPORT_KIND
from ..model.scenarios import SCENARIOS
from ..model.checks import as_duration, choice
from ..model.names import NAMES, CONTROLLERS, SWITCHING_POLICIES

#: The SIL's own port: never the vehicle's bus (7667), so a SIL started on the vehicle
#: computer cannot feed simulated states to the real controller or thrusters.
SIL_LCM_URL = NAMES["simulator_url"]
#: Each SIL run without an explicit URL takes a port of its own from this range,
#: so concurrent runs on one host do not share a bus.
SIL_PORTS = range(NAMES["sil_ports"][0], NAMES["sil_ports"][1] + 1)


def private_sil_url() -> str:
    """A SIL URL nobody else on this host is likely to use: a random port of SIL_PORTS
    that no local socket holds (best effort: LCM sockets share ports)."""
    import random
    import socket

    rng = random.SystemRandom()
    port = rng.choice(SIL_PORTS)
    for _ in range(20):
        port = rng.choice(SIL_PORTS)
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as probe:
            try:
                probe.bind(("", port))  # no SO_REUSEADDR: fails if an LCM socket holds the port
            except OSError:
                continue
        break
    return f"udpm://239.255.76.67:{port}?ttl=0"


#: Bytes of socket receive buffer the SIL asks for on udpm (recv_buf_size): a lockstep run
#: outpaces its passive listeners (tturt sil, lcm-logger) on a busy host, and the default
#: (about 200 datagrams) overflows within tens of milliseconds; 4 MiB holds several seconds.
SIL_RECEIVE_BUFFER = 4 << 20


def with_receive_buffer(url: str) -> str:
    """A udpm URL with recv_buf_size (SIL_RECEIVE_BUFFER, within the host's
    net.core.rmem_max, so that LCM has no reason to warn), unless it sets one."""
    if not url.startswith("udpm://") or "recv_buf_size" in url:
        return url
    size = SIL_RECEIVE_BUFFER
    with contextlib.suppress(OSError, ValueError):
        size = min(size, int(Path("/proc/sys/net/core/rmem_max").read_text()))
    return f"{url}{'&' if '?' in url else '?'}recv_buf_size={size}"


#: Signing link ids of the SIL's senders: replay windows are per (channel, link id).
SIL_LINK_IDS = {"tturt-controller": 0, "tturt-sim": 1, "sil": 2}
STARTUP_TIMEOUT = 20.0  # s: generous for a loaded 2-core machine
MAX_DURATION = 1e5  # s of run (28 h): its states are kept in memory (about 1 GB at 100 Hz)
STOP_TIMEOUT = 10.0
_PR_SET_PDEATHSIG = 1


class SilError(RuntimeError):
    """A process failed to start, died, or did not stop; the message has its output."""


@dataclass
class SilOptions:
    duration: float = 30.0  #: s of closed loop after the set point is first sent
    #: s, controller and simulated servo; None: the scenario's (0.6 for the paper's)
    tilt_duration: float | None = None
    #: Hz, controller loop; None: 100, or 1 / control_period of a scenario file
    rate: float | None = None
    controller: str | None = None  #: the control law; None: the scenario's (pdsmc)
    #: a name of tturt.SWITCHING_POLICIES, given to tturt-controller as --switching-policy;
    #: None: a scenario file's, else the controller's default (see default_switching_policy())
    switching_policy: str | None = None
    #: a controller preset (tturt.run.simulation.PRESETS, or a file) over the scenario's controller
    preset: str | None = None
    #: control while tilting, and its allocation while the servo moves (simulate's
    #: tilt_control, tilt_allocation); None: the scenario's (or the preset's)
    tilt_control: bool | None = None
    tilt_allocation: str | None = None
    #: one of the paper's scenarios, or a scenario file: the whole scenario goes to both
    #: daemons (tturt-sim --config, tturt-controller --config)
    scenario: str = "simulation"
    #: None: a private URL per run (private_sil_url()); never the vehicle's bus (7667). A
    #: udpm URL gets recv_buf_size (with_receive_buffer) unless it sets one.
    lcm_url: str | None = None
    #: the run's LCM log (lcm-logger's; a lockstep run's written by run_sil itself), with
    #: the run's description on RUN_CHANNEL (docs/logs.md)
    log: str | None = None
    sensor_rate: float | None = None  #: Hz, tturt-sim state messages; None: the scenario's (100)
    realtime: bool = True  #: let tturt-controller ask for SCHED_FIFO
    #: simulate()'s plant arguments (vehicle, cg_offset, current, body_wrench, max_thrust,
    #: thrust_time_constant, failed_thrusters, eta_noise_std, water and seed, ...) over the scenario's
    plant: dict = field(default_factory=dict)
    #: lockstep: tturt-controller ticks on each state, tturt-sim waits for each command:
    #: deterministic, faster than real time, the same run as tturt.simulate
    lockstep: bool = False
    #: the daemon's limits on how fast the tracked set point moves (limits.setpoint_speed,
    #: setpoint_turn_rate); False: none, the set point at once, as tturt.simulate does
    setpoint_rate_limit: bool = True
    #: the scenario's sensors section over its own: delay (s) and link faults (loss,
    #: burst, burst_length, duplicate, reorder, seed), injected by tturt-sim
    sensors: dict = field(default_factory=dict)
    #: signed messages (docs/signing.md): both daemons get this key file (--key-file) and
    #: the SIL signs its set points with it (link id SIL_LINK_IDS["sil"]); None: unsigned
    key_file: str | None = None
    #: the controller publishes each predictive evaluation's rollouts (tturt-controller
    #: --publish-rollouts, on CHANNELS["rollouts"]): a viewer shows them, a log keeps them.
    #: The predictive policy only.
    publish_rollouts: bool = False

    def validate(self) -> dict:
        """Checks every value before any process starts (ValueError naming it); returns
        what the run's report will say of the daemons' files (scenario_files()[2])."""
        as_duration("duration", self.duration, positive=True)
        if float(self.duration) > MAX_DURATION:
            raise ValueError(f"duration: at most {MAX_DURATION:g} s (a SIL run keeps its states in memory), "
                             f"got {self.duration!r}")
        if self.lcm_url is not None and not str(self.lcm_url).startswith(("udpm://", "tcpq://")):
            raise ValueError(f"lcm_url: the daemons are processes of their own: a udpm:// (or tcpq://) URL, got "
                             f"{self.lcm_url!r}")
        if self.tilt_duration is not None:
            as_duration("tilt_duration", self.tilt_duration)
        if self.rate is not None and not (1.0 <= float(self.rate) <= 2000.0):
            raise ValueError(f"rate must be in [1, 2000] Hz, got {self.rate!r}")
        if self.controller is not None:
            choice("controller", self.controller, CONTROLLERS)
        if self.switching_policy is not None:
            choice("switching_policy", self.switching_policy, SWITCHING_POLICIES)
        if self.sensor_rate is not None:
            as_duration("sensor_rate", self.sensor_rate, positive=True)
        if self.key_file is not None:
            self.link()  # a missing, open or malformed key file: ValueError now, not a daemon's exit 2
        return self.scenario_files()[2]  # every value checked, before any process starts

    def link(self):
        """The SIL's own end of the signed links (off without a key file)."""
        from .._ext import _node

        return _node.SignedLink(str(Path(self.key_file).resolve()) if self.key_file else "", SIL_LINK_IDS["sil"])

    def spec(self):
        """The run as a tturt.RunSpec: the scenario with these options over it."""
        from ..run.runs import RunSpec

        options = dict(self.plant)
        if self.tilt_duration is not None:
            options["tilt_duration"] = self.tilt_duration
        if self.controller is not None:
            options["controller"] = self.controller
        if self.switching_policy is not None:
            options["switching_policy"] = self.switching_policy
        if self.preset is not None:
            options["preset"] = self.preset
        for name in ("tilt_control", "tilt_allocation"):
            if getattr(self, name) is not None:
                options[name] = getattr(self, name)
        if self.scenario in SCENARIOS:
            paper = SCENARIOS[self.scenario]
            return RunSpec(eta0=paper.eta0, eta_d=paper.eta_d, **{**paper.options, **options})
        return RunSpec(scenario=self.scenario, **options)

    def scenario_files(self) -> tuple[str, str, dict]:
        """The two daemons' files, as text: tturt-sim's scenario and tturt-controller's
        configuration, both from the one scenario; and what the report says of them."""
        from .._ext import _node

        scenario = self.spec().scenario_of()
        if self.sensor_rate is not None:
            scenario.sensors.rate = float(self.sensor_rate)
        if self.sensors:  # through the description: names and values checked as in a file
            sensors = {**scenario.sensors.to_dict(), **self.sensors}
            sensors["faults"] = {**scenario.sensors.to_dict()["faults"], **self.sensors.get("faults", {})}
            from ..files.jsonio import json_text

            scenario.sensors = _core.SensorParams.from_yaml(json_text(sensors), "sensors")
            try:
                scenario.validate()
            except ValueError as exc:
                raise ValueError(f"sensors: {exc}") from None
        faults = scenario.sensors.to_dict()["faults"]
        injected = {k: faults[k] for k in ("loss", "burst", "duplicate", "reorder") if faults[k] > 0}
        if self.lockstep and injected:
            shown = ", ".join(f"{k} {v:g}" for k, v in injected.items())
            raise ValueError("sensors.faults: a lockstep run has no link faults (a lost state stalls it, a "
                             "duplicated or overtaken one is foreign traffic there); run them on the clock, "
                             f"without lockstep (got {shown})")
        config = _node.default_controller_config()
        config.model = scenario.vehicle
        if self.scenario in SCENARIOS:  # the paper's: the daemon's own controller, these options over it
            controller = config.controller
            law = scenario.controller.law
            controller.law, controller.tilt_duration = law, scenario.controller.tilt_duration
            if self.preset is not None:  # the preset's law, terms, policy, tilt control and gains
                from ..model.library import PRESET_FIELDS

                for name in PRESET_FIELDS:
                    setattr(controller, name, getattr(scenario.controller, name))
            if self.switching_policy is not None:
                controller.policy = scenario.controller.policy
            for name in ("tilt_control", "tilt_allocation"):
                if getattr(self, name) is not None:
                    setattr(controller, name, getattr(scenario.controller, name))
            if "max_thrust" in self.plant:
                controller.max_thrust = scenario.controller.max_thrust
            config.controller = controller
            config.rate = 100.0 if self.rate is None else float(self.rate)
        else:  # a scenario file says what the controller is
            config.controller = scenario.controller
            if not math.isfinite(config.controller.max_thrust):  # a simulation's ideal thrusters: the vehicle's
                config.controller.max_thrust = scenario.vehicle.thrusters.max_thrust
            config.spread_ticks_from_rate = True
            config.rate = 1.0 / scenario.controller.control_period if self.rate is None else float(self.rate)
        if not self.setpoint_rate_limit:
            config.setpoint_rate_limit = False
        config.validate()
        # The run as tturt.simulate would make it: tturt-sim's scenario with the controller
        # tturt-controller runs (its policy, thrust limit, period) and the run's length.
        run = _core.Scenario(scenario)
        run.controller = config.controller
        run.simulation.t_end = float(self.duration)
        if self.publish_rollouts and config.switching_policy != "predictive":
            raise ValueError("publish_rollouts: only the predictive policy has rollouts; this run's policy is "
                             f"{config.switching_policy}")
        summary = {"controller": _name(config.controller.law, CONTROLLERS),
                   # a controller that misjudges its servo, on purpose (plant.servo_tilt_duration)
                   "servo_mismatch": scenario.plant.servo.tilt_duration != config.controller.tilt_duration,
                   "switching_policy": config.switching_policy, "tilt_duration": config.controller.tilt_duration,
                   "rate": config.rate, "eta_d": list(scenario.eta_d), "vehicle": scenario.vehicle.to_dict(),
                   "max_thrust": config.controller.max_thrust, "setpoint_rate_limit": config.setpoint_rate_limit,
                   "run_scenario": run.to_yaml(RUN_HEADER)}
        return scenario.to_yaml(SIL_HEADER), _node.format_controller_config(config), summary


SIL_HEADER = "The scenario of a tturt sil run (tturt-sim --config)."
RUN_HEADER = ("A tturt sil run as a scenario: tturt-sim's, with tturt-controller's controller and the run's "
              "duration (tturt simulate --scenario FILE makes the same run when the daemon's set-point rate "
              "limit is off).")


def _name(value, names: dict) -> str:
    return next(name for name, v in names.items() if v == value)


def default_switching_policy() -> str:
    """The switching policy tturt-controller runs when none is given (its built-in config)."""
    from .._ext import _node

    return _node.default_controller_config().switching_policy


def _die_with_parent(sig: int):
    """preexec_fn for lcm-logger, which has no option for it: `sig` when tturt sil dies.
    (The tturt daemons do this themselves: --stop-with-parent.)"""
    libc = ctypes.CDLL(None, use_errno=True)

    def set_death_signal():
        libc.prctl(_PR_SET_PDEATHSIG, sig, 0, 0, 0)

    return set_death_signal


def _niced(increment: int, then=None):
    """preexec_fn: a lower scheduling priority (any user may lower their own), then `then`."""
    import os

    def lower():
        os.nice(increment)
        if then is not None:
            then()

    return lower


#: A lockstep run is a round trip as fast as the two daemons go: on a busy host it would
#: starve its passive listener (tturt sil, which records its log), whose socket buffer
#: would then overflow. The daemons run this much nicer, so the listener comes first.
LOCKSTEP_NICE = 10


class _Process:
    """A child process with its output in a file, stopped by a signal and reaped."""

    def __init__(self, name: str, argv: list[str], folder: Path, death_signal: int | None = None, nice: int = 0):
        self.name = name
        self.output_path = folder / f"{name}.log"
        self.kept: str | None = None
        preexec = None if death_signal is None else _die_with_parent(death_signal)
        if nice:
            preexec = _niced(nice, preexec)
        with open(self.output_path, "w") as output:  # the child keeps its own descriptor
            self.popen = subprocess.Popen(argv, stdout=output, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                                          start_new_session=True, preexec_fn=preexec)

    def output(self) -> str:
        """What it printed; once stopped, kept (its folder may be gone by the report)."""
        if self.kept is not None:
            return self.kept
        return self.output_path.read_text(errors="replace")

    def alive(self) -> bool:
        return self.popen.poll() is None

    def stop(self, sig: int = signal.SIGTERM, timeout: float = STOP_TIMEOUT) -> int:
        """Signals and reaps; SIGKILL after `timeout` (then SilError)."""
        if self.alive():
            self.popen.send_signal(sig)
            try:
                self.popen.wait(timeout)
            except subprocess.TimeoutExpired:
                self.popen.kill()
                self.popen.wait()
                raise SilError(f"{self.name} did not stop within {timeout} s of signal {sig}:\n{self.output()}")
        if self.kept is None:
            with contextlib.suppress(OSError):
                self.kept = self.output_path.read_text(errors="replace")
        return self.popen.returncode


def open_lcm(url: str):
    """The SIL's bus: LCM's C++ API under Python (daemons.LcmBus), which no datagram crashes."""
    from .daemons import LcmBus

    try:
        return LcmBus(url)
    except RuntimeError:
        raise SilError(f"cannot open LCM at {url!r}: check the URL; for udpm:// the host needs a multicast "
                       "route, e.g. as root: ip route add 224.0.0.0/4 dev lo") from None


@contextlib.contextmanager
def _signals_interrupt():
    """SIGTERM and SIGHUP end the run like Ctrl-C does: through the orderly shutdown."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def interrupt(signum, _frame):
        raise KeyboardInterrupt(f"signal {signum}")

    # A SIGHUP the user chose to ignore (nohup) stays ignored.
    previous = {sig: signal.signal(sig, interrupt) for sig in (signal.SIGTERM, signal.SIGHUP)
                if signal.getsignal(sig) is not signal.SIG_IGN}
    try:
        yield
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)


def run_document(options: "SilOptions", scenario_text: str, config_text: str, **run) -> bytes:
    """What a logged SIL says of its run on RUN_CHANNEL, for `tturt replay` and the log's
    metrics: the mode, the duration, the start (the first set point's utime; None until
    it is sent), the scenario tturt-sim read and the configuration tturt-controller read."""
    import json

    from .._version import __version__

    document = {"kind": RUN_KIND, "schema_version": 1, "tturt_version": __version__, "lockstep": options.lockstep,
                "duration": options.duration, "start_utime": None, "diverged_at": None, "interrupted": False,
                **run, "controller_config": config_text, "scenario": scenario_text}
    return json.dumps(document).encode()


def run_sil(options: SilOptions, on_progress: Callable[[float], None] | None = None) -> dict:
    """Runs the scenario through the real daemons; returns the run's report (docs/sil.md).
    Raises SilError when a process fails; KeyboardInterrupt after stopping everything,
    with the report of the run so far as its `report` attribute (marked interrupted) once
    the run had started."""
    options.validate()
    options = dataclasses.replace(options, lcm_url=with_receive_buffer(options.lcm_url or private_sil_url()))
    with SilSession(options, on_progress) as session:
        return session.run()


#: What tturt-sim says when the simulated vehicle leaves the model's domain.
DIVERGED = "left the model's domain"


class SilSession:
    """One SIL run: its bus, its processes and what it hears. Set-up (`__init__`, the
    logger, the daemons' arguments) and shut-down (`shut_down`, `close`) are shared; the
    two ways of stepping differ: `run_fixed_rate` on the wall clock, `run_lockstep` on
    the simulated one."""

    def __init__(self, options: SilOptions, on_progress: Callable[[float], None] | None = None):
        self.options, self.on_progress = options, on_progress
        self.scenario_text, self.config_text, self.summary = options.scenario_files()
        self.eta_d = np.asarray(self.summary["eta_d"], dtype=float)
        try:
            self.programs = {name: str(executable(name)) for name in ("tturt-sim", "tturt-controller", "lcm-logger")}
        except FileNotFoundError as exc:
            raise SilError(str(exc)) from exc
        self.lc = open_lcm(options.lcm_url)
        self.link = options.link()
        self.recorder = self._open_recorder()
        self.counts = {name: 0 for name in CHANNELS.values()}
        self.states: list[tuple[float, np.ndarray, np.ndarray, int]] = []  # (arrival, eta, nu, utime)
        self.last = {"status": None, "thrust": None, "undecodable": 0}
        #: what the daemons could not have taken: commands of another controller, messages
        #: whose signature the link refuses (signed); a run with any is `tainted`
        self.foreign = {"commands": 0, "states": 0, "refused_by_signature": 0}
        self.controller_source: int | None = None  # drawn with the daemons' command lines
        self.plant_source: int | None = None
        self.processes: dict[str, _Process] = {}
        self.start_utime: int | None = None  # the first set point's utime, once sent
        self.subscriptions = [self.lc.subscribe(channel, self.on_message) for channel in CHANNELS.values()]
        for subscription in self.subscriptions:  # a lockstep run outpaces the pump: keep every message
            subscription.set_queue_capacity(100_000)

    def _open_recorder(self):
        """A lockstep run's log is written here, from what this process hears (every
        message: its queues hold 100,000); lcm-logger's LCM queue of 30 messages overflows
        whenever a run that outpaces real time gets ahead of it on a busy host. A
        fixed-rate run's log is lcm-logger's (its own receive times, which replaying a
        fixed-rate log relies on)."""
        if not (self.options.log and self.options.lockstep):
            return None
        import lcm

        try:
            return lcm.EventLog(str(self.options.log), "w", overwrite=True)
        except (IOError, OSError, ValueError) as exc:
            raise ValueError(f"--log {self.options.log}: cannot write it ({exc})") from None

    def __enter__(self) -> "SilSession":
        return self

    def __exit__(self, *_exc) -> None:
        self.close()

    def close(self) -> None:
        for subscription in self.subscriptions:
            self.lc.unsubscribe(subscription)
        self.subscriptions = []
        if self.recorder is not None:
            self.recorder.close()
            self.recorder = None

    # --- the bus --------------------------------------------------------------------

    def publish_setpoint(self, setpoint) -> None:
        """Signed with a key file, on the wall clock (docs/signing.md)."""
        self.lc.publish(CHANNELS["setpoint"], setpoint.encode(), self.link)

    def record(self, channel: str, data: bytes) -> None:
        self.recorder.write_event(int(time.time() * 1e6), channel, data)

    def describe_run(self, **run) -> None:
        """The run's description, for its log: written into a lockstep log, published for
        lcm-logger otherwise (nobody else listens to RUN_CHANNEL)."""
        document = run_document(self.options, self.scenario_text, self.config_text,
                                plant_source=self.plant_source, controller_source=self.controller_source,
                                digest_check=not self.summary["servo_mismatch"], **run)
        if self.recorder is not None:
            self.record(RUN_CHANNEL, document)
        elif self.options.log:
            self.lc.publish(RUN_CHANNEL, document)

    def on_message(self, channel, data) -> None:
        from .. import msgs

        self.counts[channel] = self.counts.get(channel, 0) + 1
        if self.recorder is not None:
            self.record(channel, data)
        if self.link.enabled:  # signed: score only what the daemons could accept
            verdict, data = self.link.open(channel, data, time.time_ns() // 1000)
            if verdict != "accepted":
                self.foreign["refused_by_signature"] += 1
                return
        try:
            if channel == CHANNELS["state"]:
                msg = msgs.vehicle_state_t.decode(data)
                if self.plant_source is not None and msg.source != self.plant_source:
                    self.foreign["states"] += 1  # tturt-controller refuses it too
                    return
                self.states.append((time.monotonic(), np.array(msg.eta), np.array(msg.nu), msg.utime))
            elif channel == CHANNELS["status"]:
                self.last["status"] = msgs.controller_status_t.decode(data)
            elif channel == CHANNELS["thrust"]:
                command = msgs.thrust_command_t.decode(data)
                if self.controller_source is not None and command.source != self.controller_source:
                    self.foreign["commands"] += 1  # tturt-sim refuses it too
                    return
                self.last["thrust"] = command
        except ValueError:  # somebody else's garbage on our channels: counted, not fatal
            self.last["undecodable"] += 1

    def pump(self, seconds: float) -> None:
        """Handle messages for `seconds` without ever blocking past it."""
        end = time.monotonic() + seconds
        while (remaining := end - time.monotonic()) > 0:
            if select.select([self.lc.fileno()], [], [], remaining)[0]:
                self.lc.handle_timeout(0)

    def setpoint(self, utime: int):
        from .. import msgs

        setpoint = msgs.setpoint_t()
        setpoint.utime, setpoint.eta_d = utime, list(self.eta_d)
        return setpoint

    # --- the processes ----------------------------------------------------------------

    def fail(self, message: str) -> SilError:
        details = "\n".join(f"--- {p.name} ---\n{p.output()}" for p in self.processes.values())
        return SilError(f"{message}\n{details}")

    def shut_down(self) -> dict:
        """Controller first (its zero-thrust command is heard and logged), then the
        plant, then the logger; each escalates to SIGKILL if it hangs."""
        codes, errors = {}, []
        for name, sig in (("tturt-controller", signal.SIGTERM), ("tturt-sim", signal.SIGTERM),
                          ("lcm-logger", signal.SIGINT)):
            if name not in self.processes:
                continue
            try:  # each one, whatever happened to the one before
                codes[name] = self.processes[name].stop(sig)
                if name == "tturt-controller":
                    self.pump(0.3)
            except BaseException as exc:  # noqa: BLE001 - a second Ctrl-C must not skip the rest
                errors.append(f"{name}: {exc!r}")
                with contextlib.suppress(BaseException):
                    self.processes[name].popen.kill()
        if errors:
            raise SilError("\n".join(errors))
        return codes

    def start_logger(self, folder: Path) -> None:
        """lcm-logger for a fixed-rate run's log, heard from the run's first message on."""
        self.processes["lcm-logger"] = _Process("lcm-logger", [
            self.programs["lcm-logger"], "-f", "-q", f"--lcm-url={self.options.lcm_url}",
            str(Path(self.options.log).resolve())], folder, death_signal=signal.SIGINT)
        self.wait_for_logger(Path(self.options.log))

    def wait_for_logger(self, path: Path) -> None:
        """Until lcm-logger has written the run's first description: it then hears the
        bus, and the log holds the run from its first message (`tturt replay` starts from
        a fresh controller: it needs the controller's first tick)."""
        logger, marker = self.processes["lcm-logger"], RUN_CHANNEL.encode()
        deadline = time.monotonic() + STARTUP_TIMEOUT
        while True:
            self.describe_run()
            self.pump(0.05)
            with contextlib.suppress(OSError):
                if marker in path.read_bytes():
                    return
            if not logger.alive():
                raise self.fail(f"lcm-logger exited with {logger.popen.returncode} at start")
            if time.monotonic() > deadline:
                raise self.fail(f"lcm-logger wrote nothing to {path} within {STARTUP_TIMEOUT} s")

    def daemon_args(self, folder: Path) -> tuple[list[str], list[str]]:
        """tturt-sim's and tturt-controller's command lines, from one scenario: the
        plant's parts to tturt-sim, the vehicle and the controller to tturt-controller."""
        options = self.options
        (folder / "scenario.yaml").write_text(self.scenario_text)
        (folder / "controller.yaml").write_text(self.config_text)
        sim = [self.programs["tturt-sim"], "--config", str(folder / "scenario.yaml"), "--lcm-url", options.lcm_url,
               "--stop-with-parent"]
        controller = [self.programs["tturt-controller"], "--config", str(folder / "controller.yaml"), "--lcm-url",
                      options.lcm_url, "--quiet", "--stop-with-parent"]
        # The pair: tturt-sim takes commands only from this controller's id, the controller
        # states only from this plant's (any other is foreign: a lockstep run then ends with
        # exit 1, a clock-paced one counts them and the harness scores none of them).
        self.controller_source = secrets.randbelow(1 << 52) + 1
        self.plant_source = secrets.randbelow(1 << 52) + 1
        sim += ["--controller-source", str(self.controller_source), "--source", str(self.plant_source)]
        controller += ["--source", str(self.controller_source), "--plant-source", str(self.plant_source)]
        if self.summary["servo_mismatch"]:  # its states name the other servo: take them all the same
            controller.append("--no-digest-check")
        if not options.realtime:
            controller.append("--no-realtime")
        if options.publish_rollouts:
            controller.append("--publish-rollouts")
        if options.key_file is not None:
            key = str(Path(options.key_file).resolve())
            sim += ["--key-file", key, "--link-id", str(SIL_LINK_IDS["tturt-sim"])]
            controller += ["--key-file", key]
        return sim, controller

    # --- the run ------------------------------------------------------------------

    def run(self) -> dict:
        """The run, fixed-rate or lockstep, and its report; on any exception everything
        is stopped (a KeyboardInterrupt carries the report so far)."""
        with tempfile.TemporaryDirectory(prefix="tturt-sil-") as folder, _signals_interrupt():
            folder = Path(folder)
            try:
                if self.options.log and self.recorder is None:
                    self.start_logger(folder)
                sim_args, controller_args = self.daemon_args(folder)
                step = self.run_lockstep if self.options.lockstep else self.run_fixed_rate
                diverged_at = step(folder, sim_args, controller_args)
                codes = self.shut_down()
            except BaseException as exc:
                self._abort(exc)
                raise
        return self.report(codes, diverged_at)

    def _abort(self, exc: BaseException) -> None:
        with contextlib.suppress(Exception):
            self.describe_run(start_utime=self.start_utime, duration=None, interrupted=True)
        codes = {}
        with contextlib.suppress(SilError):
            codes = self.shut_down()
        if isinstance(exc, KeyboardInterrupt) and self.start_utime is not None and self.last["status"] is not None:
            # The run so far, for the caller to keep (tturt sil --json writes it).
            with contextlib.suppress(Exception):
                exc.report = {**self.report(codes, None), "interrupted": True}

    def run_fixed_rate(self, folder: Path, sim_args: list, controller_args: list) -> float | None:
        """Both daemons on the wall clock; the set point resent each second. Returns the
        time of a divergence (None if none)."""
        self.processes["tturt-sim"] = _Process("tturt-sim", sim_args, folder)
        self.processes["tturt-controller"] = _Process("tturt-controller", controller_args, folder)
        self._wait_for_both()
        # The run starts with its first set point: its utime, on the monotonic clock
        # tturt-sim stamps its states with, is the start of the run's window.
        self.start_utime = int(time.monotonic() * 1e6)
        start = self.start_utime * 1e-6
        self.describe_run(start_utime=self.start_utime)
        duration, next_setpoint, diverged_at = self.options.duration, start, None
        while (elapsed := time.monotonic() - start) < duration:
            if time.monotonic() >= next_setpoint:  # latched by the controller; resent for late joiners
                utime = self.start_utime if next_setpoint == start else int(time.monotonic() * 1e6)
                self.publish_setpoint(self.setpoint(utime))
                next_setpoint += 1.0
            diverged_at = self._check_processes(elapsed)
            if diverged_at is not None:
                break
            self.pump(min(0.1, max(0.0, duration - elapsed)))
            if self.on_progress is not None:
                self.on_progress(min(elapsed, duration))
        self.describe_run(start_utime=self.start_utime, diverged_at=diverged_at)
        return diverged_at

    def _wait_for_both(self) -> None:
        """Both daemons up: states flowing and the controller's status heard."""
        deadline = time.monotonic() + STARTUP_TIMEOUT
        while not (self.states and self.last["status"] is not None):
            if time.monotonic() > deadline:
                raise self.fail(f"no state and status within {STARTUP_TIMEOUT} s")
            for p in self.processes.values():
                if not p.alive():
                    raise self.fail(f"{p.name} exited with {p.popen.returncode} at start")
            self.pump(0.05)

    def _check_processes(self, elapsed: float) -> float | None:
        """`elapsed` if tturt-sim's vehicle left the model's domain (a result, not a
        failure); a SilError if a process died; else None."""
        for p in self.processes.values():
            if not p.alive() and p.name == "tturt-sim" and DIVERGED in p.output():
                return elapsed
            if not p.alive():
                raise self.fail(f"{p.name} died with {p.popen.returncode} at t = {elapsed:.1f} s")
        return None

    def run_lockstep(self, folder: Path, sim_args: list, controller_args: list) -> float | None:
        """tturt-controller ticks on each state at its utime, tturt-sim steps on once that
        tick's command is back. No wall clock decides anything: the run is deterministic
        and as fast as the round trips allow. Returns the time of a divergence (None if
        none)."""
        self.processes["tturt-controller"] = _Process("tturt-controller", controller_args + ["--lockstep"], folder,
                                                      nice=LOCKSTEP_NICE)
        self.start_utime = 0  # the simulated clock's start: the run's window starts here
        self.describe_run(start_utime=0)
        deadline = time.monotonic() + STARTUP_TIMEOUT
        while self.last["status"] is None or self.last["status"].setpoints_received < 1:  # latched before a state
            if time.monotonic() > deadline or not self.processes["tturt-controller"].alive():
                raise self.fail(f"tturt-controller did not take the set point within {STARTUP_TIMEOUT} s")
            self.publish_setpoint(self.setpoint(0))
            self.pump(0.1)
        duration = self.options.duration
        sim = self.processes["tturt-sim"] = _Process(
            "tturt-sim", sim_args + ["--lockstep", "--duration", repr(float(duration))], folder, nice=LOCKSTEP_NICE)
        allowed = LOCKSTEP_TIMEOUT_FACTOR * duration + STARTUP_TIMEOUT
        deadline = time.monotonic() + allowed
        while sim.alive():
            if time.monotonic() > deadline:
                raise self.fail(f"the lockstep run took longer than {allowed:.0f} s")
            if not self.processes["tturt-controller"].alive():
                raise self.fail(f"tturt-controller died with {self.processes['tturt-controller'].popen.returncode}")
            self.pump(0.05)
            if self.on_progress is not None and self.states:
                self.on_progress(min(self.states[-1][3] * 1e-6, duration))
        self.pump(0.3)  # the last states and commands
        diverged_at = None
        if sim.popen.returncode != 0 and DIVERGED in sim.output():
            diverged_at = self.states[-1][3] * 1e-6 if self.states else 0.0
        elif sim.popen.returncode != 0:
            raise self.fail(f"tturt-sim exited with {sim.popen.returncode}")
        self.describe_run(start_utime=0, diverged_at=diverged_at)
        return diverged_at

    def states_beyond_published(self) -> int:
        """States heard beyond those tturt-sim says it published when it stops (0 when it
        did not say)."""
        sim = self.processes.get("tturt-sim")
        said = re.findall(r"(\d+) states published", sim.output()) if sim is not None else []
        return max(0, self.counts.get(CHANNELS["state"], 0) - int(said[-1])) if said else 0

    def report(self, codes: dict, diverged_at: float | None) -> dict:
        """The run's report. Its metrics are tturt.run.metrics.state_metrics of the states heard:
        those whose utime lies in [start_utime, start_utime + duration), timed by their utime
        (lockstep: the simulated time; fixed rate: the monotonic clock of the set point's
        utime), the very numbers RunLog.metrics() gives for the run's log."""
        options, summary, start_utime = self.options, self.summary, self.start_utime
        utimes = np.array([utime for _, _, _, utime in self.states], dtype=np.int64)
        eta = np.array([row[1] for row in self.states]).reshape(-1, 6)
        run = metrics.state_metrics(utimes, eta, self.eta_d, start_utime, duration=options.duration,
                                    diverged_at=diverged_at)
        status, thrust = self.last["status"], self.last["thrust"]
        # By source, and beyond what tturt-sim published: a forger who copies the plant's id
        # passes the first count, never the second.
        foreign = {**self.foreign, "states": max(self.foreign["states"], self.states_beyond_published()),
                   "undecodable": self.last["undecodable"]}
        if status is not None and status.mismatched_states > 0:
            raise self.fail(f"the daemons disagree on the run: tturt-controller refused {status.mismatched_states} "
                            "state(s) whose vehicle or tilt duration is not its own")
        return {
            "scenario": options.scenario,
            "kind": SIL_REPORT_KIND,
            "controller": summary["controller"],
            "switching_policy": summary["switching_policy"],
            "tilt_duration": summary["tilt_duration"],
            "rate": summary["rate"],
            "plant": dict(options.plant),
            "vehicle": summary["vehicle"],
            "max_thrust": summary["max_thrust"],
            "duration": options.duration,
            "lcm_url": options.lcm_url,
            "lockstep": options.lockstep,
            "converged": run["converged"],
            "diverged_at": diverged_at,  # s after the set point, when tturt-sim's vehicle left the model's domain
            "final_max_dimless": run["final_max_dimless"],
            "mean_error_norm": run["mean_error_norm"],
            "steady_offset": run["steady_offset"],  # m, rad: |mean e| over the last 10 s of the states heard
            "switches": int(status.switches),
            "states_in_run": run["states"],
            "start_utime": int(start_utime),
            "deadline_misses": int(status.deadline_misses),
            "period_error_p50_us": float(status.period_error_p50_us),
            "period_error_p99_us": float(status.period_error_p99_us),
            "period_error_max_us": float(status.period_error_max_us),
            "compute_p50_us": float(status.compute_p50_us),
            "compute_p99_us": float(status.compute_p99_us),
            "compute_max_us": float(status.compute_max_us),
            "controller_ticks": int(status.ticks),
            "final_mode": int(status.mode),
            "final_mode_name": next((name[len("MODE_"):] for name, value in vars(type(status)).items()
                                     if name.startswith("MODE_") and value == status.mode), "?"),
            "final_thrust_zero": bool(thrust is not None and all(f == 0.0 for f in thrust.thrust)),
            "rejected": {"packets": int(status.rejected_packets), "states": int(status.rejected_states),
                         "setpoints": int(status.rejected_setpoints)},
            "signed": options.key_file is not None,
            "refused_by_signature": {"unsigned": int(status.unsigned_messages), "bad": int(status.bad_signatures),
                                     "replayed": int(status.replayed_messages), "old": int(status.old_messages)},
            "messages": dict(self.counts),
            "undecodable": self.last["undecodable"],
            # Traffic of other senders: a clock-paced run carries on (the daemons refuse it),
            # and says so; a lockstep run ends with exit 1 at the first foreign message.
            "foreign": foreign,
            "tainted": any(foreign.values()),
            "exit_codes": codes,
            "log": options.log,
            # Everything needed to rerun it: the run as a scenario (tturt-sim's, with the
            # controller tturt-controller ran and the duration: tturt.RunSpec(scenario=
            # report["spec"]) is the same run in tturt.simulate when setpoint_rate_limit is
            # off; the daemon's limit on how fast the set point moves has no counterpart in
            # simulate) and the controller's configuration (tturt-controller --config,
            # tturt replay --controller-config).
            "spec": _scenario_mapping(summary["run_scenario"]),
            "setpoint_rate_limit": summary["setpoint_rate_limit"],
            "controller_config": self.config_text,
        }


#: A lockstep run may take this many times its simulated duration of wall time (loaded machine).
LOCKSTEP_TIMEOUT_FACTOR = 10.0


def _scenario_mapping(text: str) -> dict:
    """The complete mapping of a scenario's YAML text."""
    from ..run.runs import to_json
    from ..model.library import SEARCH_DIRS

    return to_json(_core.load_scenario(text, "scenario", SEARCH_DIRS).to_dict())


__all__ = ["SIL_LCM_URL", "SIL_PORTS", "private_sil_url", "SilError", "SilOptions", "default_switching_policy", "run_sil"]
