"""The Dask engine: the same cases and a byte-identical cases.csv as the local engine,
on a LocalCluster of two workers and on a scheduler with workers started as separate
processes on localhost; Ctrl-C leaves no workers behind."""

import shutil
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest
from proc_helpers import HAVE_PROC, alive, descendants

pytest.importorskip("distributed")

SWEEP = ('[sweep]\ntarget = "pinch"\nmode = "grid"\nfigures = false\noutputs = "summary"\n'
         '[grid]\n"load.force_scale" = [1.0, 1.5, 2.0, 2.5, 3.0, 3.5]\n'
         '[set]\n"trajectory.duration_s" = 0.12\n"trajectory.move_end_s" = 0.1\n')


def batch(*args, timeout=300):
    return subprocess.run([sys.executable, "-m", "mjfinger", "batch", *map(str, args)], capture_output=True, text=True,
                          timeout=timeout)


@pytest.fixture(scope="module")
def local_csv(tmp_path_factory):
    d = tmp_path_factory.mktemp("local")
    (d / "s.toml").write_text(SWEEP)
    p = batch(d / "s.toml", "--out", d / "b", "--jobs", "2")
    assert p.returncode == 0, p.stderr
    return (d / "b" / "cases.csv").read_bytes()


def test_local_cluster_equals_the_local_engine(tmp_path, local_csv):
    (tmp_path / "s.toml").write_text(SWEEP)
    p = batch(tmp_path / "s.toml", "--out", tmp_path / "b", "--jobs", "2", "--engine", "dask")
    assert p.returncode == 0, p.stderr
    assert (tmp_path / "b" / "cases.csv").read_bytes() == local_csv
    # resume: nothing left to run, the same file
    p = batch(tmp_path / "s.toml", "--out", tmp_path / "b", "--jobs", "2", "--engine", "dask")
    assert p.returncode == 0 and "0 to run" in p.stderr
    assert (tmp_path / "b" / "cases.csv").read_bytes() == local_csv


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_a_scheduler_with_separate_worker_processes(tmp_path, local_csv):
    bindir = Path(sys.executable).parent
    dask_cli = shutil.which("dask", path=str(bindir)) or shutil.which("dask")
    if dask_cli is None:
        pytest.skip("the dask command is not installed")
    port = _free_port()
    address = f"tcp://127.0.0.1:{port}"
    procs = [subprocess.Popen([dask_cli, "scheduler", "--host", "127.0.0.1", "--port", str(port), "--no-dashboard"],
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)]
    try:
        time.sleep(2.0)
        procs.append(subprocess.Popen([dask_cli, "worker", address, "--nworkers", "2", "--nthreads", "1", "--no-dashboard"],
                                      stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
        time.sleep(3.0)
        (tmp_path / "s.toml").write_text(SWEEP)
        p = batch(tmp_path / "s.toml", "--out", tmp_path / "b", "--engine", "dask", "--scheduler", address)
        assert p.returncode == 0, p.stderr
        assert (tmp_path / "b" / "cases.csv").read_bytes() == local_csv
    finally:
        for q in reversed(procs):
            q.terminate()
            try:
                q.wait(timeout=20)
            except subprocess.TimeoutExpired:
                q.kill()


def test_an_unreachable_scheduler_is_a_clear_error(tmp_path):
    (tmp_path / "s.toml").write_text(SWEEP)
    p = batch(tmp_path / "s.toml", "--out", tmp_path / "b", "--engine", "dask", "--scheduler", f"tcp://127.0.0.1:{_free_port()}")
    assert p.returncode == 2 and "cannot reach a Dask scheduler" in p.stderr and "Traceback" not in p.stderr


@pytest.mark.skipif(not HAVE_PROC, reason="needs Linux /proc to see the workers")
def test_ctrl_c_on_a_dask_sweep_leaves_no_workers(tmp_path):
    # enough cases that the sweep is still running when the interrupt comes, however fast a case is
    scales = ", ".join(f"{1 + 0.01 * k:.2f}" for k in range(400))
    (tmp_path / "s.toml").write_text('[sweep]\ntarget = "pinch"\nmode = "grid"\nfigures = false\noutputs = "summary"\n'
                                     f'[grid]\n"load.force_scale" = [{scales}]\n[set]\n"trajectory.duration_s" = 1.5\n')
    p = subprocess.Popen([sys.executable, "-m", "mjfinger", "batch", str(tmp_path / "s.toml"), "--out", str(tmp_path / "b"),
                          "--jobs", "2", "--engine", "dask"], stderr=subprocess.PIPE, text=True)
    seen: set[int] = set()
    deadline = time.time() + 120
    while time.time() < deadline and len(seen) < 2:
        seen |= set(descendants(p.pid))
        time.sleep(0.2)
    assert len(seen) >= 2, "no workers started"
    time.sleep(2.0)
    seen |= set(descendants(p.pid))
    p.send_signal(signal.SIGINT)
    code = p.wait(timeout=60)
    err = p.stderr.read()
    assert code == 130 and "interrupted" in err, err
    time.sleep(1.0)
    assert not [w for w in seen if alive(w)], "workers left behind"


@pytest.mark.parametrize("engine", ["dask", "local"])
def test_a_terminal_ctrl_c_is_quiet_and_leaves_no_residue(tmp_path, engine):
    """A terminal's Ctrl-C reaches the whole foreground process group: the workers and
    Dask's nanny get SIGINT too. Exit 130 with one error line, no worker tracebacks or
    nanny log lines, and no half-written case folder or case lock left in the batch."""
    import os

    # enough cases that the sweep is still running when the interrupt comes, however fast a case is
    scales = ", ".join(f"{1 + 0.01 * k:.2f}" for k in range(400))
    (tmp_path / "s.toml").write_text('[sweep]\ntarget = "pinch"\nmode = "grid"\nfigures = false\noutputs = "summary"\n'
                                     f'[grid]\n"load.force_scale" = [{scales}]\n')
    out = tmp_path / "b"
    p = subprocess.Popen([sys.executable, "-m", "mjfinger", "batch", str(tmp_path / "s.toml"), "--out", str(out),
                          "--jobs", "2", "--engine", engine], stderr=subprocess.PIPE, text=True, start_new_session=True)
    deadline = time.time() + 120
    while time.time() < deadline and not list(out.glob("case0*")):  # cases are running
        time.sleep(0.05)
    assert list(out.glob("case0*")), "no case finished"
    os.killpg(p.pid, signal.SIGINT)
    code = p.wait(timeout=60)
    err = p.stderr.read()
    assert code == 130, err
    assert [ln for ln in err.splitlines() if ln.startswith("error:")] == ["error: interrupted"], err
    for noise in ("Traceback", "KeyboardInterrupt", "CancelledError", "ERROR", "WARNING"):
        assert noise not in err, err
    time.sleep(1.0)
    assert sorted(q.name for q in out.iterdir() if q.name.startswith(".case")) == [], "residue left in the batch"
