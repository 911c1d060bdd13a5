"""Every file reader is bounded: a device, a FIFO (with or without a writer) or a socket is
refused before it is read, nothing blocks, a file over the reader's limit is refused
without being read, and the error is a ValueError naming the file (exit 2 from the CLI).
One reader does it, the core's read_regular_file, for the daemons and Python alike."""
import os
import socket
import threading
import time
from pathlib import Path

import pytest

import tturt
from tturt import _core, _node
from tturt.files.text import read_json
from tturt.run.runs import ResultStore

from cli_helpers import tturt_cli

#: Each reader, called on a path: what it must refuse.
READERS = {
    "scenario": lambda p: tturt.RunSpec.load(p),
    "simulate(scenario=)": lambda p: tturt.simulate(scenario=str(p), t_end=0.1),
    "gains JSON": lambda p: read_json(p),
    "controller config": lambda p: _node.load_controller_config(str(p)),
    "key file": lambda p: _node.SignedLink(str(p)),
    "vehicle file": lambda p: _core.VehicleParams.from_file(str(p)),
}


def _bad_files(tmp_path):
    zero = tmp_path / "zero.yaml"
    zero.symlink_to("/dev/zero")
    fifo = tmp_path / "fifo.yaml"
    os.mkfifo(fifo)
    sparse = tmp_path / "sparse.yaml"
    with open(sparse, "wb") as f:
        f.truncate(2 << 30)  # 2 GB of holes: nothing on disk
    sock_path = tmp_path / "sock.yaml"
    sock = socket.socket(socket.AF_UNIX)
    sock.bind(str(sock_path))
    return {"/dev/zero": (zero, "character device"), "FIFO": (fifo, "FIFO"),
            "2 GB sparse file": (sparse, "2147483648 bytes"), "socket": (sock_path, "socket")}, sock


@pytest.mark.parametrize("reader", list(READERS))
def test_every_reader_refuses_devices_fifos_sockets_and_huge_files_at_once(tmp_path, reader):
    files, sock = _bad_files(tmp_path)
    try:
        for kind, (path, message) in files.items():
            start = time.perf_counter()
            with pytest.raises(ValueError, match=message) as info:
                READERS[reader](path)
            assert path.name in str(info.value), (kind, info.value)
            assert time.perf_counter() - start < 1.0, kind
    finally:
        sock.close()


def test_a_fifo_with_a_writer_is_refused_and_not_read(tmp_path):
    fifo = tmp_path / "fed.yaml"
    os.mkfifo(fifo)
    stop = threading.Event()

    def feed():  # an endless writer: a reader that read it would never end
        fd = os.open(fifo, os.O_WRONLY)  # blocks until the reader opens
        try:
            while not stop.is_set():
                os.write(fd, b"a: 1\n" * 1000)
        except BrokenPipeError:
            pass
        finally:
            os.close(fd)

    writer = threading.Thread(target=feed, daemon=True)
    writer.start()
    start = time.perf_counter()
    with pytest.raises(ValueError, match="fed.yaml: is a FIFO"):
        tturt.RunSpec.load(fifo)
    assert time.perf_counter() - start < 1.0
    stop.set()
    try:  # release the writer if it is still waiting for a reader
        os.close(os.open(fifo, os.O_RDONLY | os.O_NONBLOCK))
    except OSError:
        pass
    writer.join(2.0)


def test_at_most_the_limit_plus_one_byte_is_read():
    # /proc files say size 0 and hold more: the size is caught by the read, not the stat.
    with pytest.raises(ValueError, match=r"/proc/self/maps: over 16 bytes; a test file is at most 16 bytes"):
        _core.read_regular_file("/proc/self/maps", 16, "test file")
    assert _core.read_regular_file("/proc/self/maps", 1 << 20, "test file").startswith(b"")


def test_a_runs_file_that_is_not_regular_is_refused_naming_it(tmp_path):
    os.mkfifo(tmp_path / "runs.jsonl")
    with pytest.raises(ValueError, match=r"runs.jsonl: is a FIFO"):
        ResultStore(tmp_path, [])


@pytest.mark.slow  # processes of their own
@pytest.mark.parametrize("argv", [("config", "check", "{}"), ("simulate", "--gains", "{}", "--plot", ""),
                                  ("simulate", "--scenario", "{}", "--plot", "")])
def test_the_cli_refuses_a_fifo_with_exit_2_naming_it(tmp_path, argv):
    fifo = tmp_path / "fifo.yaml"
    os.mkfifo(fifo)
    proc = tturt_cli(*(a.format(fifo) for a in argv), timeout=20)
    assert proc.returncode == 2, proc.stderr
    assert proc.stderr.strip() == f"tturt: error: {'gains: ' if '--gains' in argv else ''}{fifo}: is a FIFO, not a " \
        f"{'JSON file' if '--gains' in argv else 'parameter file' if argv[0] == 'config' else 'scenario file'} " \
        "(a regular file)", proc.stderr


@pytest.mark.slow  # it starts the daemons
@pytest.mark.parametrize("name", ["tturt-controller", "tturt-sim"])
def test_the_daemons_refuse_a_fifo_or_device_config_with_exit_2_at_once(tmp_path, name):
    import subprocess

    from tturt.vehicle.daemons import executable

    fifo = tmp_path / "fifo.yaml"
    os.mkfifo(fifo)
    for path, kind in ((fifo, "a FIFO"), (Path("/dev/zero"), "a character device")):
        proc = subprocess.run([str(executable(name)), "--config", str(path)], capture_output=True, text=True,
                              timeout=10)
        assert proc.returncode == 2 and f"{path}: is {kind}, not a parameter file" in proc.stderr, proc.stderr
