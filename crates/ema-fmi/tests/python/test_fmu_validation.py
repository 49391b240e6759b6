"""What FMPy sees when it gives the FMU (FMI 3.0 or 2.0) what it cannot run: each is
fmi3Error or fmi2Error with a log line that says what and why, where a silent OK with NaN or
garbage used to come back."""

import fmpy
import numpy as np
import pytest
from fmpy.fmi1 import FMICallException

from conftest import collecting_logger


def run(fmu_path, **options):
    messages, logger = collecting_logger()

    with pytest.raises(FMICallException) as failure:
        fmpy.simulate_fmu(fmu_path, fmi_type="CoSimulation", stop_time=0.01, logger=logger,
                          **options)
    assert failure.value.status == 3
    return [text for status, text in messages if status == 3]


def test_the_thermal_switch_is_refused(versioned_fmu):
    errors = run(versioned_fmu, start_values={"thermal.enabled": True})
    assert any("thermal.enabled = true" in e and "14-state" in e for e in errors), errors


def test_an_absurd_tolerance_is_refused(versioned_fmu):
    errors = run(versioned_fmu, relative_tolerance=1e300)
    assert any("tolerance = 1e300 is out of range" in e for e in errors), errors


def test_an_absurd_input_is_refused(versioned_fmu):
    signal = np.array([(0.0, 1e12), (0.01, 1e12)],
                      dtype=[("time", np.float64), ("external_force", np.float64)])
    errors = run(versioned_fmu, input=signal)
    assert any("external_force = 1e12 is out of range" in e for e in errors), errors
