"""Bad input through Python is refused before any run, with the library's message: the
same refusals as the command line's."""

import pytest

import ema


def refused(call, *expected):
    with pytest.raises(ema.EmaError) as error:
        call()
    for text in expected:
        assert text in str(error.value), str(error.value)


def test_a_sweep_of_one_key_against_itself_is_refused():
    refused(lambda: ema.sweep(ema.Parameters(), "prsm.clearance", [1e-6], "modes",
                              key2="prsm.clearance", values2=[2e-6]),
            "key2", "a key other than `key`")


def test_a_sweep_beyond_the_physical_range_is_refused_before_it_starts():
    refused(lambda: ema.sweep(ema.Parameters(), "prsm.contact_stiffness", [1e8, 1e300],
                              "modes"),
            "value 2 of 2 is refused, so the sweep is not started", "1e14 N/m")


def test_an_absurd_parameter_is_refused_with_its_range():
    p = ema.Parameters()
    refused(lambda: p.__setitem__("structure.surface_inertia", 1e-300),
            "structure.surface_inertia", "from 1e-8 to 1e6")


def test_the_thermal_network_is_not_run_silently_in_a_plain_simulation():
    p = ema.Parameters()
    p["thermal.enabled"] = True
    refused(lambda: ema.simulate(p, "step", trace=False),
            "thermal.enabled", "mission run")


def test_a_bounded_tolerance_beyond_the_parameter_range_is_refused():
    wide = {"prsm.contact_stiffness": {"distribution": "uniform", "lower": 1e8, "upper": 1e300}}
    refused(lambda: ema.monte_carlo(wide, 2, "step"), "the draws reach it", "1e14 N/m")
