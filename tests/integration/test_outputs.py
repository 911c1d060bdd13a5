"""Outputs: a path that is not a file is refused before the run, and a write that fails
(a full disk) is exit 1 naming the failure, never "wrote". --plot /dev/full printed
"wrote /dev/full"; --json on a full disk was exit 2, as if the input were bad."""
import resource
import signal
import subprocess
import sys

import pytest

from cli_helpers import tturt_cli

pytestmark = pytest.mark.slow  # processes of their own


@pytest.mark.parametrize("option", ["--plot", "--json", "--write-spec"])
def test_a_device_as_an_output_is_refused_before_the_run(option):
    argv = ["simulate", "--t-end", "2", option, "/dev/full"] + ([] if option == "--plot" else ["--plot", ""])
    proc = tturt_cli(*argv, timeout=60)
    assert proc.returncode == 2, proc.stderr
    assert proc.stderr.strip() == f"tturt: error: {option} /dev/full: is not a regular file; outputs are files " \
        "(/dev/null, /dev/stdout, /dev/stderr excepted)", proc.stderr
    assert "wrote" not in proc.stdout


def test_a_write_that_fails_for_want_of_room_is_a_failure_not_wrote(tmp_path):
    def small_files():  # files of at most 64 bytes: the report's write fails as on a full disk
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
        resource.setrlimit(resource.RLIMIT_FSIZE, (64, 64))

    out = tmp_path / "r.json"
    proc = subprocess.run([sys.executable, "-m", "tturt.cli", "simulate", "--t-end", "2", "--plot", "", "--json",
                           str(out)], capture_output=True, text=True, timeout=60, preexec_fn=small_files)
    assert proc.returncode == 1, proc.stderr
    assert proc.stderr.strip() == "tturt: failed: cannot write: File too large", proc.stderr


def test_null_and_the_standard_streams_are_outputs_still():
    proc = tturt_cli("simulate", "--t-end", "2", "--plot", "", "--json", "/dev/stdout", timeout=60)
    assert proc.returncode in (0, 3) and '"kind": "tturt simulate"' in proc.stdout, proc.stderr
