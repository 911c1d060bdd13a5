"""The tturt command line as the tests run it: a fresh interpreter, text out and err."""
import os
import subprocess
import sys


def tturt_cli(*args, timeout: float = 300, cwd=None, env_drop: tuple = ()) -> subprocess.CompletedProcess:
    """`python -m tturt.cli ARGS` (each argument str()'d), captured; `env_drop`: variables
    the child must not see (e.g. DISPLAY, so that a viewer never opens)."""
    env = {k: v for k, v in os.environ.items() if k not in env_drop} if env_drop else None
    return subprocess.run([sys.executable, "-m", "tturt.cli", *map(str, args)], capture_output=True, text=True,
                          timeout=timeout, cwd=cwd, env=env)
