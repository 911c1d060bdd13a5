"""Where the compiled daemons live, and the console-script launchers for them.

pip installs `tturt-controller` and `tturt-sim` into <site-packages>/tturt/bin (their
RPATH reaches the lcm wheel's liblcm); the console scripts replace the Python process
with the executable, so signals and exit codes are the daemon's own.
"""
from __future__ import annotations

import os
import sys
from pathlib import Path

from .._ext import _core

#: The vehicle's LCM URL, from the core's registry of names.
DEFAULT_LCM_URL = _core.NAMES["vehicle_url"]
#: The package's folder: the daemons are in its bin/, lcm-spy's classes in its share/java/.
PACKAGE_DIR = Path(__file__).resolve().parent.parent  # tturt/: bin/, share/


def executable(name: str) -> Path:
    """Path of a tturt executable (`tturt-controller`, `tturt-sim`) or of an LCM tool."""
    candidate = PACKAGE_DIR / "bin" / name
    if candidate.is_file():
        return candidate
    if name.startswith("lcm-"):
        import lcm  # the lcm wheel keeps its ELF tools in <site-packages>/bin

        candidate = Path(lcm.__file__).resolve().parent.parent / "bin" / name
        if candidate.is_file():
            return candidate
    raise FileNotFoundError(f"{name} is not installed beside tturt ({PACKAGE_DIR}); reinstall with pip")


def message_jar() -> Path | None:
    """The Java classes of tturt.msgs for lcm-spy, if the build had a JDK."""
    candidate = PACKAGE_DIR / "share" / "java" / "tturt_msgs.jar"
    return candidate if candidate.is_file() else None


def spy(lcm_url: str) -> int:
    """Runs lcm-spy with the TTURT types on its class path, so it decodes every field."""
    jar = message_jar()
    env = dict(os.environ)
    if jar is not None:
        env["CLASSPATH"] = f"{jar}:{env['CLASSPATH']}" if env.get("CLASSPATH") else str(jar)
    else:
        print("tturt spy: tturt_msgs.jar was not built (no JDK at install time): channels only", file=sys.stderr)
    path = str(executable("lcm-spy"))
    os.execve(path, [path, f"--lcm-url={lcm_url}"], env)
    return 0  # not reached


def _exec(name: str) -> None:
    path = str(executable(name))
    os.execv(path, [path, *sys.argv[1:]])


def controller_main() -> None:
    _exec("tturt-controller")


def sim_main() -> None:
    _exec("tturt-sim")


class _Subscription:
    def __init__(self, channel, handler):
        self.channel, self.handler = channel, handler

    def set_queue_capacity(self, capacity: int) -> None:
        """The C++ listener keeps up to 100,000 messages per channel already."""


class LcmBus:
    """The calls of lcm.LCM a live Python listener makes (subscribe, handle_timeout,
    publish, fileno), through tturt._bus.Listener, LCM's C++ API: lcm 1.5.3's Python
    binding segfaults on a datagram whose channel name has no terminating NUL, and any
    process on the bus can send one."""

    def __init__(self, url: str):
        from .._ext import _bus

        self._listener = _bus.Listener(url)
        self._handlers: dict = {}

    def subscribe(self, channel: str, handler) -> _Subscription:
        self._listener.subscribe(channel)
        subscription = _Subscription(channel, handler)
        self._handlers.setdefault(channel, []).append(subscription)
        return subscription

    def unsubscribe(self, subscription: _Subscription) -> None:
        self._handlers.get(subscription.channel, []).remove(subscription)

    def handle_timeout(self, timeout_ms: int) -> int:
        messages = self._listener.poll(int(timeout_ms))
        for channel, data in messages:
            for subscription in list(self._handlers.get(channel, [])):
                subscription.handler(channel, data)
        return len(messages)

    def publish(self, channel: str, data: bytes, link=None) -> None:
        """Sends data on channel; with a tturt._node.SignedLink, sealed at the wall clock's
        now (the time base of signatures, docs/signing.md)."""
        if link is not None:
            import time

            data = link.seal(channel, data, time.time_ns() // 1000)
        self._listener.publish(channel, data)

    def fileno(self) -> int:
        return self._listener.fileno()
