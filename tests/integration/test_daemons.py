"""The real executables over real LCM: start-up errors, stale state, bad input and
SIGTERM/SIGINT. Waits are bounded with margins for a loaded 2-core machine."""
import math
import shutil
import signal
import subprocess
import time

import numpy as np
import pytest

from lcm_helpers import Bus, processes_on, start, stop, unique_url, wait_gone
from tturt import msgs
from tturt.vehicle.daemons import executable

pytestmark = pytest.mark.lcm
Status = msgs.controller_status_t


def run(name, *args, timeout=30):
    return subprocess.run([str(executable(name)), *args], capture_output=True, text=True, timeout=timeout,
                          stdin=subprocess.DEVNULL)


# --- start-up errors ---------------------------------------------------------

@pytest.mark.parametrize("text, message", [
    ("loop:\n  rate: [100\n", "bad.yaml:3: not valid YAML"),          # malformed
    ("loop:\n  rate: 100\n priority: 10\n", "bad.yaml:3: not valid YAML"),  # malformed indentation
    ("limits:\n  max_thrus: 10.0\n", "bad.yaml:2: limits.max_thrus: unknown key"),
    ("motors:\n  x: 1\n", "bad.yaml:1: motors: unknown key"),     # unknown section
    ("limits:\n  max_thrust: 60\n", "bad.yaml:2: limits.max_thrust: unknown key"),  # controller.max_thrust now
    ("loop:\n  rate: 100\n  rate: 200\n", "bad.yaml:3: loop.rate: duplicate key (first at line 2)"),
    ("loop:\n  rate: 5000.0\n", "bad.yaml:2: loop.rate: must be in [1, 2000] Hz"),  # out of range
    ("loop:\n  rate: \"100\"\n", 'bad.yaml:2: loop.rate: expected a number, got "100"'),
    ("limits:\n  state_timeout: -1.0\n", "bad.yaml:2: limits.state_timeout: must be in (0, 2] s"),
    ("controller:\n  gains:\n    kd: [439.86, 996.01, 10.0, 3.14, 41.11, 60.85]\n",
     "bad.yaml:3: controller.gains.kd[z]: breaks the stability condition"),  # eq. 18
    ("controller:\n  law: pid\n", 'bad.yaml:2: controller.law: must be one of "pd", "pdsmc", got pid'),
    ("controller:\n  angle_reference: 10\n", "bad.yaml:2: controller.angle_reference: 10 rad is more than a full turn"),
    ("vehicle:\n  mass: [96.3, 133.04, 168.57, 4.47, 9.26, -8.1]\n", "bad.yaml:2: vehicle.mass[5]: must be > 0"),
])
def test_bad_config_exits_non_zero_naming_the_problem(tmp_path, text, message):
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    proc = run("tturt-controller", "--config", str(path), "--no-realtime")
    assert proc.returncode == 2
    lines = proc.stderr.splitlines()
    assert len(lines) == 1 and message in lines[0] and str(path) in lines[0], proc.stderr


HINT = "a TOML configuration (before tturt 0.2); the configuration is YAML now: convert it with `tturt config migrate"


@pytest.mark.parametrize("name, text", [
    ("controller.toml", "[loop]\nrate = 100\n"),          # a TOML file, by its name
    ("controller.toml", "loop:\n  rate: 100\n"),          # by its name, whatever it holds
    ("controller.yaml", "# the old template\n\n[limits]\nmax_thrust = 60.0\n"),  # TOML text in a .yaml
    ("controller.conf", "\ufeff[controller]\nlaw = \"pd\"\n"),
])
def test_a_toml_configuration_gets_the_migration_hint_and_exit_2(tmp_path, name, text):
    path = tmp_path / name
    path.write_text(text)
    proc = run("tturt-controller", "--config", str(path), "--no-realtime")
    assert proc.returncode == 2
    assert proc.stderr.splitlines() == [f"tturt-controller: config error: {path}: {HINT} {path} > config.yaml`"], \
        proc.stderr


def test_a_yaml_config_with_a_bom_comments_flow_mappings_and_aliases_is_read(tmp_path):
    path = tmp_path / "c.yaml"
    path.write_bytes("\ufeff# a configuration\nloop: {rate: &r 200, status_rate: *r}  # Hz\n"
                     "controller:\n  policy: {name: hysteresis, margin: 1.5}\n".encode())
    proc = run("tturt-controller", "--config", str(path), "--print-config")
    assert proc.returncode == 0, proc.stderr
    assert "\n  rate: 200\n" in proc.stdout and "\n  status_rate: 200\n" in proc.stdout
    assert "\n    name: hysteresis\n" in proc.stdout and "\n    margin: 1.5\n" in proc.stdout


def test_the_vehicle_file_is_read_relative_to_the_config(tmp_path):
    folder = tmp_path / "robot"
    folder.mkdir()
    (folder / "other.yaml").write_text("# a lighter vehicle\nmass: [90, 133.04, 168.57, 4.47, 9.26, 8.1]\n")
    config = folder / "c.yaml"
    config.write_text("vehicle: other.yaml\n")
    # run from elsewhere: other.yaml is found beside c.yaml, not in the working folder
    proc = subprocess.run([str(executable("tturt-controller")), "--config", "robot/c.yaml", "--print-config"],
                          capture_output=True, text=True, timeout=30, stdin=subprocess.DEVNULL, cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert "\nvehicle:\n" in proc.stdout and "\n  mass: [90, 133.04, 168.57, 4.47, 9.26, 8.1]\n" in proc.stdout
    default = run("tturt-controller", "--print-config").stdout
    assert proc.stdout == default.replace("mass: [96.3,", "mass: [90,", 1)  # that and nothing else
    # a missing one: an error naming the file
    config.write_text("loop:\n  rate: 100\nvehicle: missing.yaml\n")
    proc = run("tturt-controller", "--config", str(config), "--no-realtime")
    assert proc.returncode == 2
    lines = proc.stderr.splitlines()
    assert len(lines) == 1 and f"{config}:3: vehicle: file {folder / 'missing.yaml'} does not exist" in lines[0], \
        proc.stderr
    # a bad one: its own file and line
    (folder / "other.yaml").write_text("mass: [90, 133.04, 168.57, 4.47, 9.26, 8.1]\nwidht: 0.3\n")
    config.write_text("vehicle: other.yaml\n")
    proc = run("tturt-controller", "--config", str(config), "--no-realtime")
    assert proc.returncode == 2 and f"{folder / 'other.yaml'}:2: vehicle.widht: unknown key" in proc.stderr, \
        proc.stderr


@pytest.mark.parametrize("name", ["tturt-controller", "tturt-sim"])
def test_the_daemons_tell_their_version(name):
    import tturt
    from tturt import _node

    proc = run(name, "--version")
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == f"{name} {tturt.__version__} (message signing: {'yes' if _node.SIGNING_AVAILABLE else 'no'})"


def test_missing_config_file_and_bad_options():
    proc = run("tturt-controller", "--config", "/nonexistent/controller.yaml")
    assert proc.returncode == 2 and "/nonexistent/controller.yaml" in proc.stderr
    proc = run("tturt-controller", "--bogus")
    assert proc.returncode == 2 and "--bogus" in proc.stderr
    proc = run("tturt-sim", "--sensor-rate", "abc")
    assert proc.returncode == 2 and "--sensor-rate" in proc.stderr


@pytest.mark.parametrize("name, option", [("tturt-controller", "--plant-source"), ("tturt-controller", "--source"),
                                          ("tturt-sim", "--source"), ("tturt-sim", "--controller-source")])
@pytest.mark.parametrize("value", ["0", "-3", "1.5", "abc", str(2**53 + 2)])
def test_an_id_out_of_range_is_refused_naming_the_option(name, option, value):
    proc = run(name, option, value, *(["--no-realtime"] if name == "tturt-controller" else []))
    assert proc.returncode == 2 and option in proc.stderr and "Traceback" not in proc.stderr, proc.stderr


@pytest.mark.parametrize("url", ["bogus://x", "udpm://notanaddress:7667", "udpm://239.255.76.67:notaport",
                                 "udpm://127.0.0.1:7667"])
def test_bad_lcm_url_exits_non_zero(url):
    for name in ("tturt-controller", "tturt-sim"):
        proc = run(name, "--lcm-url", url, *(["--no-realtime"] if name == "tturt-controller" else []))
        assert proc.returncode == 2, (name, proc.stderr)
        assert "cannot open LCM" in proc.stderr and url in proc.stderr


def test_the_shipped_config_is_the_default(tmp_path):
    from pathlib import Path

    from tturt import _node

    shipped = Path(__file__).resolve().parents[2] / "config" / "controller.yaml"
    text = shipped.read_text()
    # the daemon's own parser reads it to the defaults, and writes it back as it is
    assert _node.format_controller_config(_node.parse_controller_config(text, str(shipped))) == text
    assert _node.format_controller_config(_node.default_controller_config()) == text
    printed = run("tturt-controller", "--print-config").stdout
    assert printed == text
    assert run("tturt-controller", "--config", str(shipped), "--print-config").stdout == printed


# --- the running controller --------------------------------------------------

class Vehicle:
    """Plays the vehicle: publishes states and a set point, records thrust and status."""

    def __init__(self, url):
        self.bus = Bus(url)
        self.bus.listen("TTURT_THRUST", msgs.thrust_command_t)
        self.bus.listen("TTURT_STATUS", msgs.controller_status_t)
        self.state = msgs.vehicle_state_t()
        self.state.eta = [0.0] * 6
        self.state.nu = [0.0] * 6

    @property
    def thrust(self):
        return self.bus.received["TTURT_THRUST"]

    @property
    def status(self):
        return self.bus.received["TTURT_STATUS"]

    def send_setpoint(self, eta_d):
        sp = msgs.setpoint_t()
        sp.eta_d = list(eta_d)
        self.bus.publish("TTURT_SETPOINT", sp)

    def send_states(self, seconds, rate=100.0):
        for _ in range(int(seconds * rate)):
            self.state.utime = int(time.monotonic() * 1e6)  # the controller's own clock (CLOCK_MONOTONIC)
            self.bus.publish("TTURT_STATE", self.state)
            self.bus.pump(1.0 / rate)


@pytest.fixture
def controller(request, tmp_path):
    """A running tturt-controller. Its state timeout is 1 s unless the test is about
    staleness, so a scheduling pause of the test process cannot zero the thrust; the set
    point acts at once (no rate limit), so that a command can be compared with one before."""
    timeout = getattr(request, "param", 1.0)
    config = tmp_path / "controller.yaml"
    config.write_text(f"limits:\n  state_timeout: {timeout}\n  setpoint_speed: .inf\n  setpoint_turn_rate: .inf\n")
    url = unique_url()
    vehicle = Vehicle(url)
    process = start("tturt-controller", "--config", str(config), "--lcm-url", url, "--tilt-duration", "0.0",
                    "--quiet")
    try:
        assert vehicle.bus.wait_for(lambda: len(vehicle.status) > 0, timeout=15.0), "no status from the controller"
        yield process, vehicle
    finally:
        if process.poll() is None:
            process.kill()
            process.communicate()


def nonzero(command):
    return any(f != 0.0 for f in command.thrust)


@pytest.mark.parametrize("controller", [0.2], indirect=True)
def test_waits_then_controls_then_stale_state_zeroes_thrust_and_recovers(controller):
    process, vehicle = controller
    vehicle.bus.pump(0.3)
    assert vehicle.thrust and not any(nonzero(m) for _, m in vehicle.thrust)  # nothing yet: no thrust
    assert vehicle.status[-1][1].mode == Status.MODE_WAITING
    vehicle.send_setpoint([0.3, 0.0, 0.0, 0.0, 0.0, 0.0])
    start = len(vehicle.thrust)
    vehicle.send_states(0.5)
    assert any(nonzero(m) for _, m in vehicle.thrust[start:])
    assert any(m.mode == Status.MODE_ACTIVE for _, m in vehicle.status)
    # States stop: zero thrust once the last state is 0.2 s old (the configured timeout).
    silent_since = vehicle.bus.received["TTURT_THRUST"][-1][0]
    assert vehicle.bus.wait_for(lambda: not nonzero(vehicle.thrust[-1][1]), timeout=5.0)
    first_zero = next(t for t, m in vehicle.thrust if t >= silent_since and not nonzero(m))
    assert first_zero - silent_since < 2.0
    assert vehicle.bus.wait_for(lambda: vehicle.status[-1][1].mode == Status.MODE_FAULT, timeout=5.0)
    assert vehicle.status[-1][1].faults & Status.FAULT_STATE_STALE
    # Fresh states return: control resumes by itself.
    resumed = len(vehicle.thrust)
    vehicle.send_states(0.3)
    assert vehicle.bus.wait_for(lambda: any(nonzero(m) for _, m in vehicle.thrust[resumed:]), timeout=5.0)
    code, output = stop(process)
    assert code == 0, output


def test_bad_input_is_rejected_counted_and_never_reaches_the_thrusters(controller):
    process, vehicle = controller
    vehicle.send_setpoint([0.3, 0.0, 0.0, 0.0, 0.0, 0.0])
    vehicle.send_states(0.3)
    good = np.array(vehicle.thrust[-1][1].thrust)
    assert np.any(good != 0.0)
    for channel in ("TTURT_STATE", "TTURT_SETPOINT"):
        for packet in (b"", b"\x00", b"garbage" * 10, vehicle.state.encode()[:-3]):
            vehicle.bus.publish(channel, packet)
    bad = msgs.vehicle_state_t()
    bad.eta, bad.nu = [0.0, 0.0, math.nan, 0.0, 0.0, 0.0], [0.0] * 5 + [math.inf]
    far = msgs.setpoint_t()
    far.eta_d = [500.0, 0.0, 0.0, 0.0, 0.0, 0.0]
    for _ in range(5):
        vehicle.bus.publish("TTURT_STATE", bad)
        vehicle.bus.publish("TTURT_SETPOINT", far)
        vehicle.send_states(0.05)
    def counts():
        s = vehicle.status[-1][1]
        return s.rejected_packets, s.rejected_states, s.rejected_setpoints

    assert vehicle.bus.wait_for(lambda: counts() == (8, 5, 5), timeout=5.0), counts()
    assert process.poll() is None  # still running
    thrusts = np.array([m.thrust for _, m in vehicle.thrust])
    assert np.all(np.isfinite(thrusts))
    assert np.max(np.abs(thrusts)) <= 60.0 + 1e-9  # the default max_thrust
    # The set point in force is still the good one: the command did not jump.
    vehicle.send_states(0.1)
    assert vehicle.bus.wait_for(lambda: np.allclose(vehicle.thrust[-1][1].thrust, good, rtol=1e-9, atol=1e-9),
                                timeout=5.0), (vehicle.thrust[-1][1].thrust, good)
    code, output = stop(process)
    assert code == 0, output


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT])
def test_a_stop_signal_sends_zero_thrust_last_and_exits_0(controller, sig):
    process, vehicle = controller
    vehicle.send_setpoint([0.3, 0.0, 0.0, 0.0, 0.0, 0.0])
    vehicle.send_states(0.3)
    assert nonzero(vehicle.thrust[-1][1])
    code, output = stop(process, sig)
    assert code == 0, output
    vehicle.bus.pump(0.3)
    assert not nonzero(vehicle.thrust[-1][1])
    assert vehicle.status[-1][1].mode == Status.MODE_STOPPED


@pytest.mark.lcm
@pytest.mark.parametrize("tick_on_state, spin_us", [(False, 0), (True, 0), (True, 200)])
def test_ticking_on_each_state_answers_it_at_once_and_the_clock_takes_over_without_states(tmp_path, tick_on_state,
                                                                                          spin_us):
    """loop.tick_on_state: each state gets its own command within a fraction of the
    period (at the clock's deadlines, half a period on average); without states the
    clock still ticks, so staleness zeroes the thrust."""
    config = tmp_path / "controller.yaml"
    config.write_text(f"loop:\n  rate: 50\n  tick_on_state: {str(tick_on_state).lower()}\n  spin_us: {spin_us}\n"
                      "limits:\n  state_timeout: 1.0\n")
    url = unique_url()
    vehicle = Vehicle(url)
    process = start("tturt-controller", "--config", str(config), "--lcm-url", url, "--quiet", "--no-realtime")
    try:
        assert vehicle.bus.wait_for(lambda: len(vehicle.status) > 0, timeout=15.0), "no status from the controller"
        vehicle.send_setpoint([0.0, 0.0, 0.5, 0.0, 0.0, 0.0])
        sent, rng = [], np.random.default_rng(0)
        for _ in range(100):  # about 2 s at 50 Hz, at random phases of the controller's clock
            vehicle.state.utime = int(time.monotonic() * 1e6)
            sent.append(vehicle.state.utime)
            vehicle.bus.publish("TTURT_STATE", vehicle.state)
            vehicle.bus.pump(rng.uniform(0.015, 0.025))
        answered = {}
        for _, c in vehicle.thrust:
            answered.setdefault(c.state_utime, c.utime)
        delays = [answered[u] - u for u in sent[10:] if u in answered]
        # Ticking on each state answers nearly every one; on the clock, a state that another
        # follows before the next deadline is superseded (about 6 % at these intervals).
        assert len(delays) >= (80 if tick_on_state else 55), len(delays)
        if tick_on_state:
            assert np.median(delays) < 3000  # us: at once, not at the next deadline (10 ms on average)
        else:
            assert np.median(delays) > 3000
        ticks = len(vehicle.thrust)
        vehicle.bus.pump(1.5)  # no states: the clock ticks (every 1.5 periods), the state goes stale
        assert len(vehicle.thrust) - ticks >= 40
        assert vehicle.status[-1][1].faults & msgs.controller_status_t.FAULT_STATE_STALE
        assert not nonzero(vehicle.thrust[-1][1])
    finally:
        code, output = stop(process)
    assert code == 0, output


@pytest.mark.lcm
@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT])
def test_a_lockstep_sim_waiting_for_its_command_stops_on_a_signal(sig):
    """No controller answers: the sim waits for the first tick's command. A stop signal
    ends it at once (it used to stay blocked, the signal pending, until its 10 s gave up)."""
    url = unique_url()
    bus = Bus(url)
    bus.listen("TTURT_STATE", msgs.vehicle_state_t)
    sim = start("tturt-sim", "--lcm-url", url, "--lockstep")
    assert bus.wait_for(lambda: bus.received["TTURT_STATE"], timeout=20)
    sent = time.monotonic()
    code, output = stop(sim, sig=sig, timeout=5)
    assert code == 0 and time.monotonic() - sent < 5, output
    assert "no thrust command" not in output


def test_sim_publishes_states_and_follows_thrust_and_tilt():
    url = unique_url()
    bus = Bus(url)
    bus.listen("TTURT_STATE", msgs.vehicle_state_t)
    sim = start("tturt-sim", "--lcm-url", url, "--tilt-duration", "0.3", "--quiet")
    try:
        assert bus.wait_for(lambda: len(bus.received["TTURT_STATE"]) >= 20, timeout=15.0)
        first = bus.received["TTURT_STATE"][-1][1]
        assert list(first.eta) == [0.0] * 6 and first.alpha == 0.0  # at rest, no command
        command = msgs.thrust_command_t()
        command.thrust = [0.0] * 4
        command.alpha_command = math.pi / 2
        command.configuration = 1
        for _ in range(80):  # 0.8 s of commands at 100 Hz: the tilt (0.3 s) completes
            bus.publish("TTURT_THRUST", command)
            bus.pump(0.01)
        assert bus.wait_for(lambda: bus.received["TTURT_STATE"][-1][1].alpha == pytest.approx(math.pi / 2),
                            timeout=5.0)
        times = np.array([t for t, _ in bus.received["TTURT_STATE"]])
        rate = (len(times) - 1) / (times[-1] - times[0])
        assert 50.0 < rate < 200.0  # 100 Hz, loosely: the test process shares 2 cores
    finally:
        code, output = stop(sim)
    assert code == 0, output


@pytest.mark.skipif(shutil.which("setpriv") is None or shutil.which("prlimit") is None,
                    reason="needs util-linux setpriv and prlimit")
@pytest.mark.parametrize("name, extra", [("tturt-controller", []), ("tturt-sim", ["--realtime"])])
def test_without_the_right_to_lock_memory_it_says_so_and_runs(name, extra):
    """No CAP_IPC_LOCK and a finite RLIMIT_MEMLOCK, as for an ordinary user."""
    url = unique_url()
    bus = Bus(url)
    channel, decoder = (("TTURT_STATUS", msgs.controller_status_t) if name == "tturt-controller"
                        else ("TTURT_STATE", msgs.vehicle_state_t))
    bus.listen(channel, decoder)
    process = subprocess.Popen(["setpriv", "--bounding-set=-ipc_lock", "--inh-caps=-ipc_lock", "prlimit",
                                "--memlock=8388608:8388608", str(executable(name)), "--lcm-url", url, *extra],
                               stdout=subprocess.PIPE, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL, text=True)
    try:
        assert bus.wait_for(lambda: len(bus.received[channel]) >= 5, timeout=15.0), "no messages"
    finally:
        code, output = stop(process)
    assert code == 0, output
    assert "memory locking not permitted" in output


def test_a_daemon_started_with_stop_with_parent_stops_when_its_parent_is_killed():
    url = unique_url()
    bus = Bus(url)
    bus.listen("TTURT_THRUST", msgs.thrust_command_t)
    # A parent shell that starts the controller and is then killed outright.
    parent = subprocess.Popen(["sh", "-c", f'"{executable("tturt-controller")}" --lcm-url "{url}" '
                               "--stop-with-parent --quiet & wait"], stdin=subprocess.DEVNULL)
    assert bus.wait_for(lambda: len(bus.received["TTURT_THRUST"]) >= 5, timeout=15.0)
    assert processes_on(url)
    parent.kill()
    parent.wait()
    assert wait_gone(url), "the controller outlived its parent"
    bus.pump(0.3)
    assert list(bus.received["TTURT_THRUST"][-1][1].thrust) == [0.0] * 4  # it stopped the orderly way


def test_the_loop_can_spin_before_its_deadlines_and_be_pinned_to_a_core(tmp_path):
    config = tmp_path / "c.yaml"
    config.write_text("loop:\n  rate: 1000\n  spin_us: 300\n  cpu: 0\n")
    url = unique_url()
    bus = Bus(url)
    bus.listen("TTURT_STATUS", msgs.controller_status_t)
    process = start("tturt-controller", "--config", str(config), "--lcm-url", url, "--no-realtime")
    try:
        assert bus.wait_for(lambda: len(bus.received["TTURT_STATUS"]) >= 10, timeout=15.0)
        status = bus.received["TTURT_STATUS"][-1][1]
        assert status.ticks > 900  # the spinning, pinned loop runs its 1 kHz (timing: tools/soak.py)
    finally:
        code, output = stop(process)
    assert code == 0 and "loop pinned to core 0" in output, output
    for text, message in (("loop:\n  spin_us: -1\n", "loop.spin_us: must be in [0, 5000] us"),
                          ("loop:\n  cpu: -2\n", "loop.cpu: must be -1 (none) or a core number")):
        config.write_text(text)
        proc = subprocess.run([str(executable("tturt-controller")), "--config", str(config)], capture_output=True,
                              text=True, timeout=30)
        assert proc.returncode == 2 and message in proc.stderr, proc.stderr


def test_hand_started_daemons_of_different_servos_refuse_to_run_each_other():
    """A 0.6 s controller against a 1.5 s servo: the controller says what differs, once,
    raises FAULT_PARAMS_MISMATCH and commands no thrust (it had controlled the wrong servo)."""
    url = unique_url()
    bus = Bus(url)
    bus.listen("TTURT_STATUS", msgs.controller_status_t)
    bus.listen("TTURT_THRUST", msgs.thrust_command_t)
    sim = start("tturt-sim", "--lcm-url", url, "--tilt-duration", "1.5", "--quiet")
    controller = start("tturt-controller", "--lcm-url", url, "--tilt-duration", "0.6", "--no-realtime", "--quiet")
    try:
        setpoint = msgs.setpoint_t()
        setpoint.eta_d = [0.3, 0.0, 0.3, 0.0, 0.0, 0.0]
        bus.publish("TTURT_SETPOINT", setpoint)
        assert bus.wait_for(lambda: any(s.mismatched_states > 20 for _, s in bus.received["TTURT_STATUS"]), 15.0)
        last = bus.received["TTURT_STATUS"][-1][1]
        assert last.faults & msgs.controller_status_t.FAULT_PARAMS_MISMATCH and not last.active
        assert last.states_received == 0 and last.servo_digest != 0
        assert not any(any(c.thrust) for _, c in bus.received["TTURT_THRUST"])
    finally:
        code, output = stop(controller)
        stop(sim)
    lines = [ln for ln in output.splitlines() if "is not this controller's" in ln]
    assert code == 0 and len(lines) == 1, output
    assert "the plant's tilt duration" in lines[0] and "same vehicle and tilt duration" in lines[0]


@pytest.mark.parametrize("options, vehicle", [
    (["--vehicle", "tturt-long"], "tturt-long"),
    (["--cg-offset", "0", "0", "0.01"], "tturt+cg"),
])
def test_tturt_sims_states_name_the_vehicle_it_simulates(tmp_path, options, vehicle):
    """After --vehicle or --cg-offset over a scenario file, the states' digest is of the
    vehicle simulated (it had named the file's: a tturt controller took tturt-long's states)."""
    import tturt
    from tturt import _node
    from tturt.model.library import load_vehicle

    scenario = tmp_path / "s.yaml"
    scenario.write_text(tturt.RunSpec(eta0=[0, 0, 0, 0, 0, 0], eta_d=[0, 0, 0, 0, 0, 0]).scenario_of().to_yaml())
    if vehicle == "tturt+cg":
        expected = tturt.VehicleParams()
        expected.cg_offset = np.array([0.0, 0.0, 0.01])
    else:
        expected = load_vehicle(vehicle)
    url = unique_url()
    bus = Bus(url)
    bus.listen("TTURT_STATE", msgs.vehicle_state_t)
    sim = start("tturt-sim", "--config", str(scenario), "--lcm-url", url, "--quiet", *options)
    try:
        assert bus.wait_for(lambda: len(bus.received["TTURT_STATE"]) >= 3, timeout=15.0)
    finally:
        code, output = stop(sim)
    assert code == 0, output
    assert bus.received["TTURT_STATE"][-1][1].vehicle_digest == _node.vehicle_digest(expected)
    assert _node.vehicle_digest(expected) != _node.vehicle_digest(tturt.VehicleParams())
