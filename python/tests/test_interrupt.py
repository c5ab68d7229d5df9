"""Ctrl-C stops a packing at a checkpoint and raises KeyboardInterrupt
naming the folder; resume then ends where the uninterrupted run ends."""

import os
import signal
import subprocess
import sys
import textwrap
import time

import numpy as np

import voxpack

# Slow enough (a few seconds on one thread; 2,500 steps could end within the
# 0.3 s the test waits, the signal then landing after the run) that SIGINT
# lands mid-run: many particles, and a settle tolerance of 0.
LONG_SCENE = """\
seed = 9
[box]
nx = 48
ny = 48
nz = 96
[insertion]
per_event = 4
every = 2
[stop]
max_steps = 6000
settle_tolerance = 0
[[species]]
shape = "sphere"
diameter = 5
count = 1500
"""


def test_sigint_writes_a_checkpoint_and_resume_ends_as_an_unbroken_run(tmp_path):
    out = tmp_path / "run"
    script = textwrap.dedent(
        f"""
        import signal, voxpack
        # As a terminal or a notebook has it, even where this test's parent
        # ignores SIGINT (a shell starts background jobs so).
        signal.signal(signal.SIGINT, signal.default_int_handler)
        try:
            voxpack.run({LONG_SCENE!r}, {str(out)!r}, threads=1, progress=False)
        except KeyboardInterrupt as e:
            print("KeyboardInterrupt:", e, flush=True)
            raise SystemExit(130)
        print("finished before the signal", flush=True)
        """
    )
    child = subprocess.Popen(
        [sys.executable, "-c", script], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )
    # The first checkpoint is written before step 1: wait for it, then a
    # little more so that steps are under way.
    deadline = time.monotonic() + 60
    while not (out / "state.json").exists() and time.monotonic() < deadline:
        time.sleep(0.02)
    time.sleep(0.3)
    child.send_signal(signal.SIGINT)
    stdout, stderr = child.communicate(timeout=60)
    assert child.returncode == 130, (stdout, stderr)
    assert "KeyboardInterrupt: stopped at step" in stdout
    assert f"voxpack.resume('{out}')" in stdout
    # The folder holds a checkpoint before the end.
    p = voxpack.load(out)
    assert p.stop is None and 0 < p.step < 6000
    assert voxpack.verify(out)
    resumed = voxpack.resume(out, threads=2, progress=False)
    whole = voxpack.run(LONG_SCENE, progress=False)
    # The same end, at max_steps or settled, at the same step.
    assert resumed.step == whole.step and resumed.stop == whole.stop
    assert np.array_equal(resumed.solid, whole.solid)


def test_an_interrupt_of_a_packing_in_memory_says_nothing_was_kept():
    # The signal is sent 50 ms after the packing's first progress report, so
    # that it lands while the steps run, however long the start took: a
    # timer started before the run fired after it on a fast machine (the
    # scene settles at step 5,400 whatever its max_steps, in under half a
    # second) and before its steps on a loaded one, and either way Python,
    # not voxpack, raised the KeyboardInterrupt. Twice LONG_SCENE's
    # particles in a box twice as tall, so that the steps last well beyond.
    endless = (
        LONG_SCENE.replace("max_steps = 6000", "max_steps = 1000000")
        .replace("nz = 96", "nz = 192")
        .replace("count = 1500", "count = 3000")
    )
    script = textwrap.dedent(
        f"""
        import os, signal, threading, voxpack
        signal.signal(signal.SIGINT, signal.default_int_handler)

        class SignalOnceStarted:
            timer = None

            def update(self, step, inserted, total, max_steps):
                if self.timer is None:
                    kill = lambda: os.kill(os.getpid(), signal.SIGINT)
                    self.timer = threading.Timer(0.05, kill)
                    self.timer.start()

            def close(self):
                pass

        try:
            voxpack.run({endless!r}, progress=SignalOnceStarted())
        except KeyboardInterrupt as e:
            print("KeyboardInterrupt:", e, flush=True)
        """
    )
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=60)
    assert "KeyboardInterrupt: stopped at step" in done.stdout, done
    assert "out=None" in done.stdout
