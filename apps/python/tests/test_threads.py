"""The computation lets other Python threads run, and Ctrl-C stops it."""

import os
import signal
import subprocess
import sys
import textwrap
import threading
import time

import numpy as np
import pytest

import graph_persistence as gp


def random_edges(m, seed=0):
    rng = np.random.default_rng(seed)
    e = rng.integers(0, m // 2, size=(m, 2))
    e = e[e[:, 0] != e[:, 1]]
    return e, rng.random(len(e))


def test_other_threads_run_during_a_computation():
    edges, weights = random_edges(2_000_000)
    gaps = []
    running = threading.Event()
    done = threading.Event()

    def ticker():
        last = time.perf_counter()
        running.set()
        while not done.is_set():
            time.sleep(0.001)
            now = time.perf_counter()
            gaps.append(now - last)
            last = now

    t = threading.Thread(target=ticker)
    t.start()
    running.wait()
    start = time.perf_counter()
    gp.persistence(edges, weights)
    elapsed = time.perf_counter() - start
    done.set()
    t.join()
    # Holding the GIL through the computation would stall the ticker for all of it; only
    # reading the arrays (a tenth of the time) holds it.
    assert max(gaps) < elapsed / 2, (max(gaps), elapsed)


SCRIPT = textwrap.dedent(
    """
    import signal, sys, time
    import numpy as np
    import graph_persistence as gp

    # A shell starting this suite in the background leaves SIGINT ignored, and Python then
    # installs no handler; Ctrl-C in a terminal is what is tested, so restore its handler.
    signal.signal(signal.SIGINT, signal.default_int_handler)
    rng = np.random.default_rng(0)
    m = int(sys.argv[2])
    e = rng.integers(0, m // 2, size=(m, 2))
    e = e[e[:, 0] != e[:, 1]]
    w = rng.random(len(e))
    print("ready", flush=True)
    try:
        if sys.argv[1] == "batch":
            gp.persistence_batch([(e, w)] * 60, triangles=True)
        else:
            gp.persistence(e, w, cycles=True)
    except KeyboardInterrupt:
        print("interrupted", flush=True)
        sys.exit(3)
    print("finished", flush=True)
    """
)


@pytest.mark.skipif(sys.platform == "win32", reason="SIGINT to a child process is POSIX")
@pytest.mark.parametrize("mode, m", [("batch", 200_000), ("single", 800_000)])
def test_ctrl_c_interrupts(tmp_path, mode, m):
    """Uninterrupted, each of these runs for 6-7 s here (a batch of 60 graphs of 2·10^5 edges
    with triangles; the cycles of 8·10^5 edges): interrupted after 1 s, the process is out
    within 3 s (in practice a fraction of a second)."""
    script = tmp_path / "work.py"
    script.write_text(SCRIPT)
    child = subprocess.Popen(
        [sys.executable, str(script), mode, str(m)], stdout=subprocess.PIPE, text=True, env=dict(os.environ)
    )
    assert child.stdout.readline().strip() == "ready"
    time.sleep(1.0)
    sent = time.perf_counter()
    child.send_signal(signal.SIGINT)
    out, _ = child.communicate(timeout=60)
    after = time.perf_counter() - sent
    assert out.strip() == "interrupted" and child.returncode == 3, out
    assert after < 3.0, after
