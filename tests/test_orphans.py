"""Workers never outlive their run: a command killed with SIGKILL (the OOM killer, a job
scheduler) leaves no worker process behind (mjfinger.core.children), and a command
started with SIGINT ignored (a script's `&`) still stops on SIGINT."""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

pytestmark = pytest.mark.skipif(not sys.platform.startswith("linux"), reason="PR_SET_PDEATHSIG and /proc are Linux's")


def _children(pid: int) -> set[int]:
    out = set()
    for task in Path(f"/proc/{pid}/task").glob("*"):
        try:
            out |= {int(c) for c in (task / "children").read_text().split()}
        except OSError:
            pass
    return out


def _alive(pid: int) -> bool:
    try:
        return Path(f"/proc/{pid}/stat").read_text().split(")")[-1].split()[0] != "Z"
    except OSError:
        return False


def _kill_when_workers_start(args: list[str], workers: int, timeout: float = 120.0) -> set[int]:
    """Start mjfinger with args, SIGKILL it once `workers` child processes run; their pids."""
    p = subprocess.Popen([sys.executable, "-m", "mjfinger", *args], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                         start_new_session=True)
    deadline = time.monotonic() + timeout
    kids: set[int] = set()
    while time.monotonic() < deadline and p.poll() is None:
        kids = _children(p.pid)
        if len(kids) >= workers:
            break
        time.sleep(0.05)
    assert p.poll() is None and len(kids) >= workers, "the workers never started"
    time.sleep(0.3)  # mid-chunk
    kids = _children(p.pid) | kids
    os.kill(p.pid, signal.SIGKILL)
    p.wait()
    return kids


def _assert_gone(kids: set[int], seconds: float = 5.0) -> None:
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline and any(_alive(k) for k in kids):
        time.sleep(0.1)
    left = [k for k in kids if _alive(k)]
    for k in left:  # (clean up before failing)
        os.kill(k, signal.SIGKILL)
    assert not left, f"workers {left} outlived their run"


def test_a_killed_run_leaves_no_chunk_worker(tmp_path):
    trial = tmp_path / "long.csv"
    n = 5 * 4096  # five chunks: two forked workers busy
    rows = "".join(f"{k * 0.001:.3f},{20 + 30 * (k % 400) / 400:.4f},0,40,20\n" for k in range(n))
    trial.write_text("t_s,mp_flex_deg,mp_add_deg,pip_deg,dip_deg\n" + rows)
    kids = _kill_when_workers_start(["run", str(trial), "--out", str(tmp_path / "r"), "--no-video", "--threads", "2"], 1)
    _assert_gone(kids)


def test_a_killed_batch_leaves_no_case_worker(tmp_path):
    kids = _kill_when_workers_start(["batch", "uncertainty", "--out", str(tmp_path / "b"), "--jobs", "2", "--samples", "8"], 2)
    _assert_gone(kids)


def _descendants(pid: int) -> set[int]:
    out, todo = set(), [pid]
    while todo:
        for c in _children(todo.pop()):
            if c not in out:
                out.add(c)
                todo.append(c)
    return out


def test_a_killed_dask_batch_leaves_no_process(tmp_path):
    """The Dask engine's local cluster (its nanny and worker processes, two levels down)
    goes with the batch too: none is left 10 s after the batch is SIGKILLed."""
    pytest.importorskip("distributed")
    p = subprocess.Popen([sys.executable, "-m", "mjfinger", "batch", "uncertainty", "--engine", "dask", "--jobs", "2",
                          "--samples", "16", "--out", str(tmp_path / "b")], stdout=subprocess.DEVNULL,
                         stderr=subprocess.DEVNULL, start_new_session=True)
    seen: set[int] = set()
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and p.poll() is None and len(seen) < 3:
        seen |= _descendants(p.pid)
        time.sleep(0.1)
    assert p.poll() is None and len(seen) >= 3, "the cluster never started"
    time.sleep(1.0)
    seen |= _descendants(p.pid)
    os.kill(p.pid, signal.SIGKILL)
    p.wait()
    _assert_gone(seen, seconds=10.0)


def test_sigint_stops_a_run_started_with_sigint_ignored(tmp_path):
    """As a script's `mjfinger run ... &` starts it: SIGINT ignored. kill -INT still ends
    it with the interrupt's exit status (130), no traceback and no results folder."""
    trial = tmp_path / "long.csv"
    rows = "".join(f"{k * 0.001:.3f},{20 + 30 * (k % 400) / 400:.4f},0,40,20\n" for k in range(60000))
    trial.write_text("t_s,mp_flex_deg,mp_add_deg,pip_deg,dip_deg\n" + rows)
    p = subprocess.Popen([sys.executable, "-m", "mjfinger", "run", str(trial), "--out", str(tmp_path / "r"), "--no-video"],
                         stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                         preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_IGN))
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and not list(tmp_path.glob(".r*")):  # its temporary results folder: it is running
        time.sleep(0.02)
    p.send_signal(signal.SIGINT)
    err = p.communicate(timeout=60)[1]
    assert p.returncode == 130, err
    assert "Traceback" not in err and not (tmp_path / "r").exists()


def test_an_interrupt_dropped_in_a_fork_hook_still_ends_the_command():
    """Python drops an exception raised inside an at-fork hook ("Exception ignored in:
    _releaseLock"): a Ctrl-C landing while a pool forks its workers was lost and the run
    went on to the end. The command's handler remembers it, and the loops over the workers'
    results raise it again (mjfinger.core.children.raise_if_interrupted); and the pools
    submit with SIGINT and SIGTERM held (submit_held), so that it does not land there."""
    from mjfinger.core import children

    children.clear_interrupt()
    try:
        children.raise_if_interrupted()  # nothing to raise yet
        try:
            children.interrupt_handler(signal.SIGINT, None)
        except KeyboardInterrupt:
            pass  # dropped, as the fork's hook drops it
        with pytest.raises(KeyboardInterrupt):
            children.raise_if_interrupted()
    finally:
        children.clear_interrupt()


def test_a_submit_holds_the_interrupt_until_it_returns():
    """submit_held: a SIGINT sent during the submit is held until the submit has returned,
    then raised in the caller (not inside the submit), and the signal mask is restored."""
    from mjfinger.core.children import submit_held

    class Pool:
        def submit(self, fn, *args):
            os.kill(os.getpid(), signal.SIGINT)  # lands while held
            return fn(*args)

    before = signal.pthread_sigmask(signal.SIG_BLOCK, set())
    old = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        with pytest.raises(KeyboardInterrupt):
            got = submit_held(Pool(), lambda x: x + 1, 1)
            assert got == 2  # the submit finished before the interrupt arrived
            time.sleep(0.05)
    finally:
        signal.signal(signal.SIGINT, old)
    assert signal.pthread_sigmask(signal.SIG_BLOCK, set()) == before
