"""Ctrl-C reaches a long computation: SIGINT sent to a Python process running a Monte Carlo
study, a sweep or a long simulation raises KeyboardInterrupt there within 0.5 s, the rayon
work is cancelled (the process then exits at once), nothing arrives as a Rust panic, and the
next computation runs normally.

The latency is the time from the parent's `kill` to the child's `except KeyboardInterrupt`,
both read on CLOCK_MONOTONIC, which the two processes share."""

import signal
import subprocess
import sys
import time

import pytest

# Each runs far longer than the test waits, even spread over many cores: a profile run takes
# some 10 ms of one core, so 100 000 samples or sweep points take minutes of 16; the profile at
# a 2 µs fixed step is 2·10⁷ steps on one.
WORK = {
    "monte_carlo": 'ema.monte_carlo({"prsm.clearance": {"distribution": "uniform", '
                   '"lower": 0.0, "upper": 2e-5}}, 100000, "profile")',
    "sweep": 'ema.sweep(ema.Parameters(), "prsm.clearance", '
             '[i * 2e-10 for i in range(100000)], "profile")',
    "simulate": 'ema.simulate(ema.Parameters(), "profile", method="rk4", fixed_step=2e-6, '
                'trace=False)',
}

CHILD = """
import sys, time
import ema
print("started", flush=True)
try:
    {work}
    print("finished", flush=True)
except KeyboardInterrupt:
    print("interrupted", time.monotonic(), flush=True)
# The interruption was withdrawn: the next computation runs to its end.
result = ema.simulate(ema.Parameters(), "step", trace=False)
print("again", result.metrics["overshoot_percent"] > 0.0, flush=True)
"""

# Latency allowed, s.
LIMIT_S = 0.5


@pytest.mark.parametrize("what", sorted(WORK))
def test_ctrl_c_raises_keyboard_interrupt_within_half_a_second(what):
    child = subprocess.Popen(
        [sys.executable, "-c", CHILD.format(work=WORK[what])],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )
    try:
        assert child.stdout.readline().strip() == "started"
        # Well into the computation (the rayon pool is up, runs are in flight).
        time.sleep(1.5)
        assert child.poll() is None, "the work ended before the signal"
        sent = time.monotonic()
        child.send_signal(signal.SIGINT)
        out, err = child.communicate(timeout=30)
        exited = time.monotonic()
    finally:
        if child.poll() is None:
            child.kill()
            child.wait()
    words = out.split()
    assert words[:1] == ["interrupted"], (out, err)
    latency = float(words[1]) - sent
    print(f"\n{what}: KeyboardInterrupt {latency * 1e3:.0f} ms after SIGINT, process gone "
          f"{(exited - sent) * 1e3:.0f} ms after it")
    assert 0.0 <= latency < LIMIT_S, f"{latency:.3f} s"
    assert words[2:] == ["again", "True"], out
    assert child.returncode == 0, err
    assert "PanicException" not in err and "panicked" not in err, err
    # The rayon work was cancelled: the process did not run the study to its end first.
    assert exited - sent < 5.0
