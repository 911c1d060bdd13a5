"""What tools/flood.py and tools/soak.py share: tturt-sim and tturt-controller on a
private loopback URL with the paper's set point, and the memory of a process."""
from __future__ import annotations

import contextlib
import math
import subprocess
import time
from pathlib import Path


from tturt import msgs
from tturt.vehicle.daemons import LcmBus, executable
from tturt.model.scenarios import SCENARIOS
from tturt.vehicle.sil import private_sil_url


def memory_kb(pid: int) -> dict:
    """VmRSS, VmHWM (peak) and VmLck of a process, kB."""
    out = {}
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        key, _, value = line.partition(":")
        if key in ("VmRSS", "VmHWM", "VmLck"):
            out[key] = int(value.split()[0])
    return out


@contextlib.contextmanager
def daemons(rate: float = 100.0, realtime: bool = True, config: str | None = None, key_file: str | None = None):
    """Yields (url, lc, sim, controller, publish_setpoint); stops both on exit. config:
    a tturt-controller configuration file; key_file: both daemons and the set point signed."""
    from tturt import _node

    url = private_sil_url()
    scenario = SCENARIOS["simulation"]
    signing = ["--key-file", key_file] if key_file else []
    sim = subprocess.Popen([str(executable("tturt-sim")), "--lcm-url", url, "--quiet", "--sensor-rate", repr(rate),
                            "--eta0", *[repr(v if i < 3 else math.degrees(v)) for i, v in enumerate(scenario.eta0)],
                            *signing, "--link-id", "1"],
                           stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    args = [str(executable("tturt-controller")), "--lcm-url", url, "--quiet", "--rate", repr(rate), *signing]
    if not realtime:
        args.append("--no-realtime")
    if config is not None:
        args += ["--config", config]
    link = _node.SignedLink(key_file or "", link_id=2)
    controller = subprocess.Popen(args, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    lc = LcmBus(url)  # LCM's C++ API: no datagram crashes it
    setpoint = msgs.setpoint_t()
    setpoint.eta_d = list(scenario.eta_d)

    def publish_setpoint():
        setpoint.utime = int(time.monotonic() * 1e6)
        lc.publish("TTURT_SETPOINT", setpoint.encode(), link)

    try:
        yield url, lc, sim, controller, publish_setpoint
    finally:
        for proc in (controller, sim):
            proc.terminate()
        for proc in (controller, sim):
            try:
                proc.wait(10)
            except subprocess.TimeoutExpired:
                proc.kill()
