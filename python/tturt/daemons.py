"""Where the compiled daemons live, and the console-script launchers for them.

pip installs `tturt-controller` and `tturt-sim` into <site-packages>/tturt/bin (their
RPATH reaches the lcm wheel's liblcm); the console scripts replace the Python process
with the executable, so signals and exit codes are the daemon's own.
"""
from __future__ import annotations

import os
import sys
from pathlib import Path

import tturt

#: The vehicle's LCM URL, from the core's registry of names.
DEFAULT_LCM_URL = tturt._core.NAMES["vehicle_url"]


def executable(name: str) -> Path:
    """Path of a tturt executable (`tturt-controller`, `tturt-sim`) or of an LCM tool."""
    for folder in tturt.__path__:
        candidate = Path(folder) / "bin" / name
        if candidate.is_file():
            return candidate
    if name.startswith("lcm-"):
        import lcm  # the lcm wheel keeps its ELF tools in <site-packages>/bin

        candidate = Path(lcm.__file__).resolve().parent.parent / "bin" / name
        if candidate.is_file():
            return candidate
    raise FileNotFoundError(f"{name} is not installed beside tturt ({list(tturt.__path__)}); reinstall with pip")


def message_jar() -> Path | None:
    """The Java classes of tturt.msgs for lcm-spy, if the build had a JDK."""
    for folder in tturt.__path__:
        candidate = Path(folder) / "share" / "java" / "tturt_msgs.jar"
        if candidate.is_file():
            return candidate
    return None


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
