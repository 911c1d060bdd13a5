"""Outputs: a path that is not a file is refused before the run, and a write that fails
(a full disk) is exit 1 naming the failure, never "wrote". --plot /dev/full printed
"wrote /dev/full"; --json on a full disk was exit 2, as if the input were bad."""
import json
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


# --- the output folder: a manifest, a lock, no file of another's overwritten -----------

def test_an_out_folder_holding_anothers_file_is_refused_unless_forced_and_the_file_is_kept(tmp_path):
    out = tmp_path / "run"
    out.mkdir()
    (out / "notes.txt").write_text("mine")
    proc = tturt_cli("simulate", "--t-end", "2", "--out", out, "--quiet")
    assert proc.returncode == 2 and "holds files tturt did not write (notes.txt)" in proc.stderr
    assert sorted(p.name for p in out.iterdir()) == ["notes.txt"]  # refused before the run: nothing written
    proc = tturt_cli("simulate", "--t-end", "2", "--out", out, "--force", "--quiet")
    assert proc.returncode in (0, 3), proc.stderr
    assert (out / "notes.txt").read_text() == "mine"
    assert "notes.txt" not in json.loads((out / ".tturt-manifest.json").read_text())["written"]


def test_a_rerun_removes_its_own_stale_outputs_and_nothing_else(tmp_path):
    out = tmp_path / "run"
    assert tturt_cli("simulate", "--t-end", "2", "--out", out, "--quiet").returncode in (0, 3)
    assert (out / "trajectory.csv").exists() and (out / "run.png").exists()
    # The same folder, no trajectory recorded this time: the earlier trajectory and figure go.
    proc = tturt_cli("simulate", "--t-end", "2", "--record-every", "0", "--out", out, "--quiet")
    assert proc.returncode in (0, 3), proc.stderr
    assert sorted(p.name for p in out.iterdir()) == [".tturt-manifest.json", "metrics.json", "scenario.yaml"]


def test_a_second_writer_on_one_folder_is_refused_at_once(tmp_path):
    from tturt.files.outputs import output_folder

    out = tmp_path / "study"
    out.mkdir()
    argv = ("simulate", "--t-end", "1", "--record-every", "0", "--plot", "", "--out", out, "--quiet")
    with output_folder(out, "a test"):
        proc = tturt_cli(*argv)
        assert proc.returncode == 2 and "another tturt command is writing there" in proc.stderr
    assert tturt_cli(*argv).returncode in (0, 3)  # the lock is gone with its holder


def test_a_damaged_manifest_is_refused_naming_it(tmp_path):
    out = tmp_path / "run"
    out.mkdir()
    (out / ".tturt-manifest.json").write_text("[1, 2")
    proc = tturt_cli("map", "--durations", "0.6", "--out", out, "--quiet")
    assert proc.returncode == 2 and ".tturt-manifest.json: not an output manifest of tturt" in proc.stderr


def test_a_map_rerun_keeps_its_runs_store_though_it_adds_nothing(tmp_path):
    """All runs resumed: runs.jsonl is read, not written; it is no stale output (it was
    removed, and the next rerun ran everything again)."""
    argv = ("map", "--durations", "0.6", "--starts", "1", "--t-end", "2", "--out", tmp_path / "m", "--quiet")
    assert tturt_cli(*argv).returncode == 0
    assert tturt_cli(*argv).returncode == 0
    assert (tmp_path / "m" / "runs.jsonl").exists()
    assert json.loads((tmp_path / "m" / "timing.json").read_text())["resumed"] > 0
