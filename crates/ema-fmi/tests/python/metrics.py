"""The metrics of spec §6, computed the same way from any sampled run (FMPy's result or the
1 ms grid of `ema simulate --out`)."""

import numpy as np

STEP_AMPLITUDE = 1e-3


def step_metrics(time, surface_position):
    overshoot = (np.max(surface_position) - STEP_AMPLITUDE) / STEP_AMPLITUDE * 100.0
    tail = surface_position[time >= 1.5 - 1e-9]
    return {"overshoot_percent": float(overshoot), "residual_p2p_m": float(np.ptp(tail))}


def profile_metrics(time, rod_position, motor_current, command_time, command):
    reference = np.interp(time, command_time, command)
    error = np.abs(reference - rod_position)
    return {
        "max_error_m": float(np.max(error)),
        "peak_current_a": float(np.max(np.abs(motor_current))),
    }


def relative_difference(a, b):
    return abs(a - b) / abs(b)
