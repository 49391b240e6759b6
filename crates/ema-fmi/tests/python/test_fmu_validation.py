"""What FMPy sees when it gives the FMU what it cannot run: each is fmi3Error with a log line
that says what and why, where a silent fmi3OK with NaN or garbage used to come back."""

import fmpy
import numpy as np
import pytest
from fmpy.fmi1 import FMICallException


def run(fmu_path, **options):
    messages = []

    def logger(environment, status, category, message):
        messages.append((status, message.decode()))

    with pytest.raises(FMICallException) as failure:
        fmpy.simulate_fmu(fmu_path, fmi_type="CoSimulation", stop_time=0.01, logger=logger,
                          **options)
    assert failure.value.status == 3
    return [text for status, text in messages if status == 3]


def test_the_thermal_switch_is_refused(fmu_path):
    errors = run(fmu_path, start_values={"thermal.enabled": True})
    assert any("thermal.enabled = true" in e and "14-state" in e for e in errors), errors


def test_an_absurd_tolerance_is_refused(fmu_path):
    errors = run(fmu_path, relative_tolerance=1e300)
    assert any("tolerance = 1e300 is out of range" in e for e in errors), errors


def test_an_absurd_input_is_refused(fmu_path):
    signal = np.array([(0.0, 1e12), (0.01, 1e12)],
                      dtype=[("time", np.float64), ("external_force", np.float64)])
    errors = run(fmu_path, input=signal)
    assert any("external_force = 1e12 is out of range" in e for e in errors), errors
