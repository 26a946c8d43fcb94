"""Interrupts stop the run: inside FCL callbacks, in plan's report gap, and batch workers.

Signals are sent at observable points (a C callback running, the re-plan frozen in its staging
gap, the workers existing), never after a sleep.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest
from small_site import small_site

from gcs_planner import interrupts
from gcs_planner.config import load_scenario
from gcs_planner.scene.build import scene_from_scenario

REPO = Path(__file__).resolve().parent.parent
GCS = str(Path(sys.executable).parent / "gcs-planner")


@pytest.fixture
def our_handlers():
    saved = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)}
    interrupts.install()
    yield
    for s, h in saved.items():
        signal.signal(s, h)


@pytest.mark.usefixtures("our_handlers")
@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_a_signal_inside_an_fcl_callback_stops_the_query(sig, monkeypatch):
    scene = scene_from_scenario(load_scenario(REPO / "configs" / "scenarios" / "paper-open-start.yaml"))
    real = scene._callback
    calls = {"n": 0}

    def callback(*args):
        calls["n"] += 1
        if calls["n"] == 1:
            signal.raise_signal(sig)  # delivered while FCL's C++ is calling us
        return real(*args)

    monkeypatch.setattr(scene, "_callback", callback)
    with pytest.raises(KeyboardInterrupt):
        for z in (1.0, 5.0, 10.0, 14.0):  # near the towers: the broad phase calls back
            for x in range(2, 30, 2):
                scene.point_free((float(x), 12.0, z), 0.5)
    assert calls["n"] >= 1


def _wait_for(predicate, timeout=300.0):
    deadline = time.monotonic() + timeout
    while not predicate():
        if time.monotonic() > deadline:
            raise AssertionError("condition not reached")
        time.sleep(0.005)


@pytest.fixture(scope="module")
def site(tmp_path_factory):
    """The single tower with fewer targets (tests/small_site.py): the signals land in the
    report's gap whatever the mission, and each re-plan costs a quarter of the CPU."""
    return small_site(tmp_path_factory.mktemp("site"))


@pytest.fixture(scope="module")
def planned(tmp_path_factory, site):
    """One finished plan of the site (the folder an interrupted re-plan must keep), with its
    report, planned once for both signals."""
    out = tmp_path_factory.mktemp("planned") / "out"
    first = subprocess.run([GCS, "plan", str(site), "-o", str(out), "--no-progress"],
                           capture_output=True, text=True, timeout=600)
    assert first.returncode == 0, first.stderr
    return out


def _frozen_in_the_gap(site: Path, out: Path, tmp_path: Path) -> tuple[subprocess.Popen, bool]:
    """Start a re-plan into ``out``; freeze it (SIGSTOP) once its staging folder exists.

    Returns the process (stopped, or ended) and whether it is frozen before publishing:
    its staging folder there without the marker that publishing writes first. A test
    process starved of the CPU on a loaded machine can look only after the ~2 s gap (the
    report), when the run is publishing or exiting: then it is not in the gap, and a signal
    sent now would land after the new folder is in place (or during the interpreter's exit,
    killing it with the default action), which is not what this test is about.
    """
    proc = subprocess.Popen([GCS, "plan", str(site), "-o", str(out), "--no-progress", "--seed", "5"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)

    def stages():
        return [p for p in tmp_path.iterdir() if p.name.startswith(".out.tmp-")]

    _wait_for(lambda: stages() or proc.poll() is not None)
    if proc.poll() is not None:
        return proc, False
    proc.send_signal(signal.SIGSTOP)
    _wait_for(lambda: Path(f"/proc/{proc.pid}/stat").read_text().split()[2] in "TtZ", 30)
    return proc, any(not (s / ".gcs-planner.json").exists() for s in stages())


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_plan_interrupted_while_writing_keeps_the_previous_folder_whole(tmp_path, sig, planned, site):
    import shutil

    out = Path(shutil.copytree(planned, tmp_path / "out"))
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    for _attempt in range(3):  # a frozen look that came too late says so; it asserts nothing
        proc, in_gap = _frozen_in_the_gap(site, out, tmp_path)
        try:
            if in_gap:
                proc.send_signal(sig)  # pending while stopped: taken first thing on SIGCONT
            proc.send_signal(signal.SIGCONT)
            _, err = proc.communicate(timeout=60)
        finally:
            proc.kill()
        if in_gap:
            break
        assert proc.returncode == 0, err  # the unsignalled run ended normally
        shutil.rmtree(out)
        out = Path(shutil.copytree(planned, tmp_path / "out"))
    else:
        pytest.fail("3 re-plans in a row were seen only after their staging gap")
    assert proc.returncode == 128 + sig, err
    lines = [line for line in err.splitlines() if not line.startswith("warning: ")]
    assert len(lines) == 1 and lines[0].startswith(f"interrupted by {signal.Signals(sig).name}"), err
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]  # no staging, no lock left


class _OtherThread:
    """A thread started before any hold, so it does not inherit the hold's signal mask
    (numpy's OpenBLAS threads start at import); :meth:`kill` has it take a signal, as the
    kernel has a thread that does not block it take one sent to the process."""

    def __init__(self) -> None:
        import queue

        self.todo: queue.Queue = queue.Queue()
        self.done = threading.Event()
        self.thread = threading.Thread(target=self._run, daemon=True)
        self.thread.start()

    def _run(self) -> None:
        while (sig := self.todo.get()) is not None:
            # to itself: on its way back from the call, before done is set (an os.kill to
            # the process may go to a sleeping OpenBLAS thread and be taken later)
            signal.pthread_kill(threading.get_ident(), sig)
            self.done.set()

    def kill(self, sig: int) -> None:
        self.done.clear()
        self.todo.put(sig)
        assert self.done.wait(10), "the other thread did not send the signal"

    def stop(self) -> None:
        self.todo.put(None)
        self.thread.join(10)


@pytest.fixture
def other_thread():
    t = _OtherThread()
    yield t
    t.stop()


@pytest.mark.usefixtures("our_handlers")
def test_a_hold_defers_a_signal_that_another_thread_takes(other_thread) -> None:
    reached = []
    with pytest.raises(interrupts.Interrupted) as caught:
        with interrupts.held():
            other_thread.kill(signal.SIGTERM)
            for i in range(10_000):  # bytecodes: the handler ran at the first of them
                reached.append(i)
    assert len(reached) == 10_000  # the block ran to its end before the interrupt
    assert caught.value.signum == signal.SIGTERM
    with interrupts.held(reraise=False) as hold:
        other_thread.kill(signal.SIGINT)
    assert hold.signum == signal.SIGINT  # recorded, not raised


@pytest.mark.usefixtures("our_handlers")
def test_a_signal_while_the_staging_folder_is_made_leaves_nothing(tmp_path, monkeypatch, other_thread) -> None:
    """1 in 25 re-plans on a loaded machine: SIGTERM inside mkdtemp, taken by another
    thread, left the empty ``.out.tmp-*`` folder (the main thread's mask held nothing)."""
    from gcs_planner import outdir

    real = outdir.make_temp_dir

    def made_then_signalled(final: Path) -> Path:
        stage = real(final)
        other_thread.kill(signal.SIGTERM)
        for _ in range(1000):  # the rest of mkdtemp: bytecodes, where CPython runs the handler
            pass
        return stage

    monkeypatch.setattr(outdir, "make_temp_dir", made_then_signalled)
    with pytest.raises(interrupts.Interrupted):
        with outdir.output_folder(tmp_path / "out", "plan"):
            pytest.fail("the block ran after the signal")
    assert sorted(p.name for p in tmp_path.iterdir()) == []  # no staging, no lock


def _children(pid):
    out = subprocess.run(["pgrep", "-P", str(pid)], capture_output=True, text=True).stdout
    return [int(x) for x in out.split()]


def _alive(pid):
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    try:  # a zombie has died; only its parent has not reaped it yet
        return Path(f"/proc/{pid}/stat").read_text().split()[2] != "Z"
    except OSError:
        return False


@pytest.mark.parametrize("sig", [signal.SIGKILL, signal.SIGTERM, signal.SIGINT])
def test_batch_workers_die_with_their_parent(tmp_path, sig):
    batch = tmp_path / "b.yaml"
    site = REPO / "configs" / "sites" / "line-220kv.yaml"
    batch.write_text(f"jobs:\n  - {{site: {site}, towers: 1-1, name: A}}\n"
                     f"  - {{site: {site}, towers: 2-2, name: B}}\n")
    # a SIGKILLed batch cannot remove its gcs-batch-progress-* folder: in tmp_path, not /tmp
    env = {**os.environ, "TMPDIR": str(tmp_path)}
    proc = subprocess.Popen([GCS, "batch", str(batch), "-o", str(tmp_path / "out"), "--workers", "2"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    try:
        _wait_for(lambda: len(_children(proc.pid)) >= 2 or proc.poll() is not None, 120)
        workers = _children(proc.pid)
        assert len(workers) >= 2, proc.poll()
        proc.send_signal(sig)
        proc.wait(timeout=30)  # it exits (it asks its workers to stop within 2 s)
        _wait_for(lambda: not any(_alive(w) for w in workers), 60)
    finally:
        proc.kill()
        _, err = proc.communicate(timeout=30)
    if sig != signal.SIGKILL:
        assert proc.returncode == 128 + sig
        # issue 25: the pool's manager thread printed InvalidStateError: CANCELLED (3/15)
        assert "Traceback" not in err and "InvalidStateError" not in err, err
        assert err.rstrip().splitlines()[-1].startswith("batch: interrupted"), err
