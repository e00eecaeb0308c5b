"""Long calls release the GIL and honour Ctrl-C."""

import os
import signal
import subprocess
import sys
import textwrap
import threading
import time

import dtfel

LONG = {
    "steps": 200000,
    "plant": {"order": 1, "known": "-0.5*x1", "basis": ["sin(u1)"], "theta": [0.1]},
    "reference": {"kind": "sine", "amplitude": 1.0, "period": 100},
    "controller": {"law": "composite", "gains": [0.8, 1.0]},
}


def test_ctrl_c_stops_a_study_promptly():
    code = textwrap.dedent(
        f"""
        import dtfel, signal, sys, time
        # Ctrl-C raises KeyboardInterrupt, as in a terminal or a notebook, even
        # when this test runs under a shell that started it in the background
        # (which leaves SIGINT ignored, and Python then installs no handler).
        signal.signal(signal.SIGINT, signal.default_int_handler)
        print("start", flush=True)
        t = time.perf_counter()
        try:
            dtfel.study({LONG!r}, {{"controller.gamma": "U(0.01,0.5)"}}, samples=100000)
        except KeyboardInterrupt:
            print("interrupted", round(time.perf_counter() - t, 2), flush=True)
            sys.exit(0)
        sys.exit(3)
        """
    )
    p = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)
    assert p.stdout.readline().strip() == "start"
    time.sleep(1.5)
    p.send_signal(signal.SIGINT)
    out, _ = p.communicate(timeout=60)
    assert p.returncode == 0, out
    assert out.startswith("interrupted"), out


def test_a_long_call_releases_the_gil():
    ticks = []
    stop = threading.Event()

    def tick():
        while not stop.is_set():
            ticks.append(time.perf_counter())
            time.sleep(0.005)

    t = threading.Thread(target=tick)
    t.start()
    try:
        start = time.perf_counter()
        # 64 points of 2e5 steps: long enough (a few tenths of a second) on a fast
        # machine for the ticking thread to be seen running beside it.
        dtfel.study(LONG, {"controller.gamma": "0.01:0.5:64"})
        end = time.perf_counter()
    finally:
        stop.set()
        t.join()
    during = [x for x in ticks if start < x < end]
    # The other thread kept running while the study ran (it would get nothing
    # if the GIL were held).
    assert end - start > 0.05
    assert len(during) >= 5, (len(during), end - start)
