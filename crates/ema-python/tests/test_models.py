"""Models as data from Python: a model read from a file and the same model built part by
part are one model, with equal figures; the reference model is the reference of the command
line; every analysis takes a model, with its names and scoped keys."""

import json
import math
import pickle
import subprocess
from pathlib import Path

import numpy as np
import pytest

import ema

ROOT = Path(__file__).resolve().parents[3]
MODELS = ROOT / "models"
EMA_BIN = __import__("os").environ.get("EMA_BIN", str(ROOT / "target" / "debug" / "ema"))


def cli(*args):
    """The CLI's JSON output for ``args``."""
    out = subprocess.run(
        [EMA_BIN, *args, "--json"], check=True, capture_output=True, text=True
    )
    return json.loads(out.stdout)


def built_pair(parameters=None):
    """``models/redundant_pair.toml``, part by part."""
    b = ema.ModelBuilder(parameters, name="redundant pair")
    surface = b.mass("surface", mass="structure.surface_mass")
    b.add("left", ema.DriveChain(), surface=surface)
    b.add("right", ema.DriveChain(), surface=surface)
    b.aerodynamic_load("aero", surface, constant_force=0.0)
    return b.build()


@pytest.fixture(scope="module")
def pair():
    return ema.Model.from_file(MODELS / "redundant_pair.toml")


def assert_same_modes(mine, theirs):
    for group in ("structural", "closed_loop"):
        assert len(mine[group]) == len(theirs[group]) > 0, group
        for a, b in zip(mine[group], theirs[group]):
            for field in ("freq_hz", "damping_ratio", "damped_freq_hz"):
                assert a[field] == b[field], (group, field)
            assert a["participation"] == b["participation"]


def test_the_pair_from_its_file_and_from_the_builder_is_one_model(pair):
    built = built_pair()
    assert built == pair
    assert built.states == pair.states and built.signals == pair.signals
    assert built.inputs == pair.inputs == ["position_command", "command_rate", "external_force"]
    assert built.chains == pair.chains == ["left", "right"]
    assert built.parameters == pair.parameters
    # A model that differs in one value of one chain is not the same model.
    assert pair.with_settings({"right.prsm.clearance": 5e-5}) != pair

    assert_same_modes(ema.modes(built), ema.modes(pair))
    a = ema.simulate(built, "step", trace=False)
    b = ema.simulate(pair, "step", trace=False)
    assert a.chains == b.chains and a.statistics["steps"] == b.statistics["steps"]
    assert a.statistics["rhs_evaluations"] == b.statistics["rhs_evaluations"]
    frequencies = [0.5, 5.0, 12.5, 40.0]
    bode = [ema.bode(m, "external_force", "right.transmission_force", frequencies)
            for m in (built, pair)]
    for field in ("magnitude", "phase_deg"):
        assert bode[0][field].tolist() == bode[1][field].tolist()
    assert ema.margins(built, loop="right") == ema.margins(pair, loop="right")


@pytest.mark.parametrize("apart, whole", [
    ("reference_blocks_apart.toml", "reference.toml"),
    ("redundant_pair_blocks_apart.toml", "redundant_pair.toml"),
])
def test_chains_declared_block_by_block_are_the_whole_chains(apart, whole):
    apart = ema.Model.from_file(MODELS / apart)
    whole = ema.Model.from_file(MODELS / whole)
    assert apart == whole
    assert apart.states == whole.states and apart.signals == whole.signals
    assert apart.inputs == whole.inputs and apart.chains == whole.chains
    assert apart.parameters == whole.parameters
    assert_same_modes(ema.modes(apart), ema.modes(whole))
    a = ema.simulate(apart, "step", trace=False)
    b = ema.simulate(whole, "step", trace=False)
    assert a.chains == b.chains and a.statistics["steps"] == b.statistics["steps"]


def test_the_builders_text_is_a_model_file_of_the_same_model():
    b = ema.ModelBuilder(name="bracketed surface")
    surface = b.mass("surface", "structure.surface_mass")
    bracket = b.mass("bracket", 1.5)
    b.add("", ema.DriveChain(), surface=bracket)
    b.spring_damper("hinge", bracket, surface, stiffness=3e8, damping=1500.0)
    b.aerodynamic_load("aero", surface)
    b.alias("current", "motor_current")
    text = b.to_toml()
    assert "[[part]]\nname = \"hinge\"\ntype = \"spring_damper\"\n" in text
    shipped = ema.Model.from_file(MODELS / "bracketed_surface.toml")
    assert b.build() == ema.Model.from_toml(text) == shipped
    assert_same_modes(ema.modes(b.build()), ema.modes(shipped))


def test_the_reference_model_is_the_reference_of_the_command_line():
    p = ema.Parameters()
    p["prsm.clearance"] = 1e-5
    reference = ema.Model.reference(p)
    shipped = ema.Model.from_file(MODELS / "reference.toml")
    assert reference == shipped.with_settings({"prsm.clearance": 1e-5})
    assert reference != shipped
    assert ema.Model.reference() == shipped
    # Built by hand, the reference is the same model again.
    b = ema.ModelBuilder(p, name="reference")
    chain = b.add("", ema.DriveChain())
    b.aerodynamic_load("aero", chain.surface)
    b.alias("current", "motor_current")
    assert b.build() == reference
    assert chain.surface.name == "surface" and chain.rod.name == "rod"

    expected = cli("simulate", "--scenario", "step", "--set", "prsm.clearance=1e-5")
    for subject in (reference, p, shipped.with_settings(["prsm.clearance=1e-5"])):
        run = ema.simulate(subject, "step", trace=False)
        assert list(run.chains) == [""]
        for name, value in run.chains[""].items():
            assert value == expected[name], name
        assert run.statistics["steps"] == expected["steps"]
    modes = cli("modes")
    for subject in (ema.Model.reference(), shipped):
        mine = ema.modes(subject)
        assert_same_modes(mine, modes)
        assert mine["series_formula_hz"] == modes["series_formula_hz"]
    assert ema.margins(shipped) == ema.margins(ema.Parameters()) == cli("margins")


def test_the_pair_is_two_reference_chains_each_carrying_half_the_surface(pair):
    # Two equal chains on one surface move together: each carries half the surface's inertia
    # and half its aerodynamic stiffness. So every mode of a reference with half the surface
    # is a mode of the pair (the chains in phase), and the pair has one more of each chain
    # mode (the chains against each other, the surface at rest).
    half = ema.Parameters()
    half["structure.surface_inertia"] = ema.Parameters()["structure.surface_inertia"] / 2
    half["structure.aero_stiffness"] = ema.Parameters()["structure.aero_stiffness"] / 2
    half["load.external_force"] = 0.0
    together, alone = ema.modes(pair), ema.modes(half)
    for group in ("structural", "closed_loop"):
        pair_hz = [m["freq_hz"] for m in together[group]]
        for mode in alone[group]:
            assert any(math.isclose(f, mode["freq_hz"], rel_tol=1e-9) for f in pair_hz), (
                group, mode["freq_hz"], pair_hz)
        assert len(pair_hz) == 2 * len(alone[group]) - 1
    # The surface's mode: one, at the half reference's frequency, shared by both chains.
    surface = max(together["closed_loop"], key=lambda m: m["participation"]["surface"])
    assert surface["participation"]["left.rod"] == pytest.approx(
        surface["participation"]["right.rod"], rel=1e-9)
    assert together["series_formula_hz"] is None  # the formula is one chain's
    # The step: the same response, to the solver's tolerance (the runs take other steps).
    run, reference = ema.simulate(pair, "step", trace=False), ema.simulate(half, "step", trace=False)
    for name in ("overshoot_percent", "residual_p2p_m", "rise_time_s"):
        for chain in ("left", "right"):
            assert run.chains[chain][name] == pytest.approx(reference.metrics[name], rel=1e-3)


def test_a_run_reports_every_chain_under_the_models_names(pair):
    wide = pair.with_settings({"right.prsm.clearance": 5e-5})
    assert wide["right.prsm.clearance"] == 5e-5
    assert wide["left.prsm.clearance"] == pair["left.prsm.clearance"] != 5e-5
    assert wide.settings == ["right.prsm.clearance=5e-5"]
    with pytest.raises(ema.EmaError, match=r"did you mean `right.prsm.clearance`"):
        pair.with_settings({"rihgt.prsm.clearance": 5e-5})
    with pytest.raises(ema.EmaError, match=r"no drive chain reads the set of"):
        pair.with_settings(["controller.position_sensor=\"lvdt\""])
    with pytest.raises(ema.EmaError, match=r"right.prsm.clearance` = -1 is out of range"):
        pair.with_settings({"right.prsm.clearance": -1.0})
    run = ema.simulate(wide, "step")
    assert set(run.chains) == {"left", "right"}
    assert run.metrics == run.chains["left"]
    for name in ("surface_position", "left.rod_position", "right.rod_position",
                 "right.motor_current", "left.voltage", "position_command"):
        assert run[name].shape == run.time.shape, name
    # The wider clearance lets the right rod lag the left one.
    gap = np.abs(run["right.rod_position"] - run["left.rod_position"]).max()
    assert gap > 1e-7
    with pytest.raises(KeyError, match="no series `rod_position`"):
        run["rod_position"]


def test_sweeps_and_monte_carlo_take_scoped_keys(pair):
    assert "right.prsm.clearance" in pair.parameters
    assert "prsm.clearance" not in pair.parameters
    assert "structure.surface_inertia" in pair.parameters  # the surface reads the shared set
    rows = ema.sweep(pair, "right.prsm.contact_stiffness", [5e7, 2e8], "modes")
    assert [r["right.prsm.contact_stiffness"] for r in rows] == [5e7, 2e8]
    assert all(r["error"] is None for r in rows)
    assert rows[0]["first_mode_hz"] != rows[1]["first_mode_hz"]
    with pytest.raises(ema.EmaError, match=r"left.prsm.clearance, right.prsm.clearance"):
        ema.sweep(pair, "prsm.clearance", [1e-6], "step")
    with pytest.raises(ema.EmaError, match=r"did you mean `left.prsm.clearance`"):
        ema.sweep(pair, "left.prsm.clearence", [1e-6], "step")
    with pytest.raises(ema.EmaError, match=r"right.prsm.clearance.*value 1 of 1 is refused"):
        ema.sweep(pair, "right.prsm.clearance", [-1.0], "step")

    tolerances = {"right.prsm.clearance": {"distribution": "uniform", "lower": 0.0,
                                           "upper": 2e-5}}
    result = ema.monte_carlo(tolerances, 3, "step", seed=4, params=pair)
    assert result.keys == ["right.prsm.clearance"] and not result.failed.size
    record = result.to_records()[1]
    sample = pair.with_settings({"right.prsm.clearance": record["right.prsm.clearance"]})
    assert record["overshoot_percent"] == ema.simulate(sample, "step", trace=False).overshoot_percent
    with pytest.raises(ema.EmaError, match=r"changes nothing"):
        ema.monte_carlo({"prsm.clearance": tolerances["right.prsm.clearance"]}, 2, "step",
                        params=pair)


def test_margins_take_the_loop_by_chain(pair):
    with pytest.raises(ema.EmaError, match=r"`loop` = none.*the model has left, right"):
        ema.margins(pair)
    right = ema.margins(pair, loop="right")
    assert right == ema.margins(pair, loop=("right.position_error", "right.measured_position"))
    left = ema.margins(pair, loop="left")
    for name, value in right.items():
        assert left[name] == pytest.approx(value, rel=1e-9), name
    assert right["phase_margin_deg"] > 0 and right["gain_margin_db"] > 0
    with pytest.raises(ema.EmaError, match=r"did you mean `right`"):
        ema.margins(pair, loop="rigth")


def test_bode_takes_any_named_input_and_output(pair):
    response = ema.bode(pair, "position_command", "surface_position", [0.1, 1.0, 100.0])
    assert response["magnitude"][0] == pytest.approx(1.0, rel=1e-2)
    assert response["magnitude"][2] < response["magnitude"][0]
    with pytest.raises(ema.EmaError, match=r"did you mean `right.rod_position`"):
        ema.bode(pair, "position_command", "right.rod_positon", [1.0])
    with pytest.raises(ema.EmaError, match=r"as an input"):
        ema.bode(pair, "left.rod_position", "surface_position", [1.0])


def test_a_refused_file_raises_with_the_line_and_the_nearest_name(tmp_path):
    text = (MODELS / "redundant_pair.toml").read_text()
    line = next(i for i, l in enumerate(text.splitlines(), 1) if "drive_chain" in l)
    path = tmp_path / "pair.toml"
    path.write_text(text.replace('type = "drive_chain"', 'type = "drive_chian"', 1))
    with pytest.raises(ema.EmaError) as raised:
        ema.Model.from_file(path)
    message = str(raised.value)
    assert f"model file {path}, line {line}, column" in message, message
    assert "`part[2].type`" in message and "did you mean `drive_chain`" in message, message
    with pytest.raises(ema.EmaError, match=rf"line {line}, .*did you mean `drive_chain`"):
        ema.Model.from_toml(path.read_text())
    with pytest.raises(ema.EmaError, match=r"did you mean `surface`"):
        ema.Model.from_toml(text.replace('node = "surface"', 'node = "surfce"'))


def test_the_builder_refuses_at_the_call_and_keeps_what_it_had():
    b = ema.ModelBuilder(name="pair")
    surface = b.mass("surface", ema.key("structure.surface_mass"))
    before = b.to_toml()
    with pytest.raises(ema.EmaError, match=r"`part\[2\].surface`.*did you mean `surface`"):
        b.add("left", ema.DriveChain(), surface="surfce")
    with pytest.raises(ema.EmaError, match=r"geared.*direct"):
        b.add("left", ema.DriveChain(kind="diect"), surface=surface)
    with pytest.raises(ema.EmaError, match=r"declares `surface` already"):
        b.mass("surface", 3.0)
    with pytest.raises(ema.EmaError, match=r"did you mean `structure.surface_mass`"):
        b.mass("bracket", "structure.surface_mas")
    with pytest.raises(ema.EmaError, match=r"a number, a parameter key"):
        b.mass("bracket", [1.0])
    with pytest.raises(ema.EmaError, match=r"top level"):
        b.add("", ema.DriveChain(ema.Parameters()), surface=surface)
    assert b.to_toml() == before
    # A chain with a set of its own: its keys are scoped, and written as its differences.
    stiff = ema.Parameters()
    stiff["prsm.contact_stiffness"] = 2e8
    chain = b.add("left", ema.DriveChain(stiff), surface=surface)
    b.add("right", ema.DriveChain(kind="direct"), surface=surface)
    b.aerodynamic_load("aero", surface, stiffness=ema.key("structure.aero_stiffness", 0.5))
    assert "[sets.left.prsm]\ncontact_stiffness = 2e8\n" in b.to_toml()
    model = b.build()
    assert model["left.prsm.contact_stiffness"] == 2e8
    assert model["right.prsm.contact_stiffness"] == ema.Parameters()["prsm.contact_stiffness"]
    assert chain.rod == ema.Node("left.rod") and chain.surface == surface
    assert "right.gear.ratio" not in model.parameters  # a direct drive has no gear
    assert "left.gear.ratio" in model.parameters


def test_a_third_chain_is_one_more_call(pair):
    b = ema.ModelBuilder(name="three chains")
    surface = b.mass("surface", "structure.surface_mass")
    for side in ("left", "middle", "right"):
        b.add(side, ema.DriveChain(), surface=surface)
    b.aerodynamic_load("aero", surface, constant_force=0.0)
    three = b.build()
    assert three.chains == ["left", "middle", "right"]
    assert len(three.states) == len(pair.states) + (len(pair.states) - 2) // 2
    closed = ema.modes(three)["closed_loop"]
    assert closed and all(m["damping_ratio"] > 0 for m in closed)
    run = ema.simulate(three, "step", trace=False)
    assert run.chains["middle"] == run.chains["left"]


def test_a_model_pickles_to_the_same_model(pair):
    wide = pair.with_settings({"right.prsm.clearance": 5e-5})
    again = pickle.loads(pickle.dumps(wide))
    assert again == wide and again.settings == wide.settings and again.path == wide.path
    built = pickle.loads(pickle.dumps(built_pair()))
    assert built == pair
    # What a Dask task runs: the batch of an unpickled model is the local one.
    tolerances = {"left.prsm.contact_stiffness": {"distribution": "normal",
                                                  "relative_sigma": 0.1}}
    args = (tolerances, 0, 2, "step", 3, None, 1)
    local = ema._monte_carlo_batch(wide, *args)
    remote = ema._run_batch(*pickle.loads(pickle.dumps((wide, *args))))
    for name in local["metric_names"]:
        assert local["metrics"][name].tobytes() == remote["metrics"][name].tobytes(), name
    assert not np.isnan(local["metrics"]["overshoot_percent"]).any()


def test_a_model_or_parameters_only():
    with pytest.raises(ema.EmaError, match=r"ema.Model or ema.Parameters, not str"):
        ema.modes("models/redundant_pair.toml")


def built_spoiler():
    """``models/spoiler_three_chains.toml``, part by part: the middle chain on a set of its
    own (a stiffer transmission, a larger clearance), the others on copies of the shared set."""
    b = ema.ModelBuilder(name="spoiler, three chains")
    spoiler = b.mass("spoiler", ema.key("structure.surface_mass", 1.5))
    middle = ema.Parameters()
    middle["structure.transmission_stiffness"] = 2e8
    middle["prsm.clearance"] = 2e-5
    b.add("inner", ema.DriveChain(), surface=spoiler)
    b.add("middle", ema.DriveChain(middle), surface=spoiler)
    b.add("outer", ema.DriveChain(), surface=spoiler)
    b.aerodynamic_load("aero", spoiler, stiffness=ema.key("structure.aero_stiffness", 1.5))
    return b.build()


# Each model of the comparisons with the command line: its file, the same model built part by
# part, the chain that jams (the pair's right one, the spoiler's outer one) and the clearance
# swept (of another chain than the first, so that the first chain's metrics see it through
# the surface only).
CLI_MODELS = {
    "redundant_pair": (MODELS / "redundant_pair.toml", built_pair, "right", "right.prsm.clearance"),
    "spoiler_three_chains": (
        MODELS / "spoiler_three_chains.toml", built_spoiler, "outer", "middle.prsm.clearance"),
}
# A jam in the step's rise (the step is at 0.1 s, 10 % to 90 % in about 11 ms): the jammed
# chain holds the surface short of the command.
JAM_ONSET_S = 0.105


@pytest.fixture(scope="module", params=sorted(CLI_MODELS))
def cli_model(request):
    """``(path, model from the file, model from the builder, jammed chain, swept key)``."""
    path, build, jammed, swept = CLI_MODELS[request.param]
    from_file, built = ema.Model.from_file(path), build()
    assert built == from_file, request.param
    return path, from_file, built, jammed, swept


def assert_same_figures(mine, theirs, where=""):
    """Every figure of ``theirs`` (the CLI's JSON) is in ``mine``, equal to the bit; the wall
    time aside, which no two runs share."""
    if isinstance(theirs, dict):
        assert isinstance(mine, dict), where
        for key, value in theirs.items():
            if key != "wall_time_s":
                assert key in mine, f"{where}.{key}"
                assert_same_figures(mine[key], value, f"{where}.{key}")
    elif isinstance(theirs, list):
        assert isinstance(mine, list) and len(mine) == len(theirs), where
        for i, (a, b) in enumerate(zip(mine, theirs)):
            assert_same_figures(a, b, f"{where}[{i}]")
    else:
        assert mine == theirs, (where, mine, theirs)


def test_the_models_names_are_the_files(cli_model):
    path, from_file, built, jammed, _ = cli_model
    assert built.states == from_file.states and built.signals == from_file.signals
    assert built.inputs == from_file.inputs == [
        "position_command", "command_rate", "external_force"]
    assert jammed in built.chains == from_file.chains
    for chain in from_file.chains:
        assert f"{chain}.rod_position" in from_file.states
        assert f"{chain}.position_error" in from_file.signals


def test_every_mode_is_the_command_lines(cli_model):
    path, from_file, built, _, _ = cli_model
    expected = cli("modes", "--model", str(path))
    assert expected["closed_loop_stable"] and expected["structural_stable"]
    for model in (from_file, built):
        mine = ema.modes(model)
        assert_same_modes(mine, expected)
        for group in ("structural", "closed_loop"):
            assert_same_figures(mine["real_poles"][group], expected["real_poles"][group], group)
        assert mine["closed_loop_stable"] == expected["closed_loop_stable"]
        assert mine["structural_stable"] == expected["structural_stable"]
        # The series formula is a single chain's.
        assert mine["series_formula_hz"] is None and expected["series_formula_hz"] is None


def test_the_jammed_chains_loop_and_response_are_the_command_lines(cli_model):
    path, from_file, built, jammed, _ = cli_model
    margins = cli("margins", "--model", str(path), "--loop", jammed)
    frequencies = [0.5, 5.0, 12.5, 40.0]
    output = f"{jammed}.transmission_force"
    # The bandwidth searched over the frequencies' span, Python's default.
    bode = cli("bode", "--model", str(path), "--input", "external_force", "--output", output,
               "--frequencies", ",".join(repr(f) for f in frequencies),
               "--f-min", "0.5", "--f-max", "40")
    assert margins["phase_margin_deg"] > 0 and margins["gain_margin_db"] > 0
    for model in (from_file, built):
        assert ema.margins(model, loop=jammed) == margins
        mine = ema.bode(model, "external_force", output, frequencies)
        assert mine["bandwidth_hz"] == bode["bandwidth_hz"]
        for field in ("freq_hz", "magnitude", "magnitude_db", "phase_deg"):
            assert mine[field].tolist() == [p[field] for p in bode["points"]], field


def test_a_step_is_the_command_lines(cli_model):
    path, from_file, built, _, _ = cli_model
    expected = cli("simulate", "--model", str(path), "--scenario", "step")
    for model in (from_file, built):
        run = ema.simulate(model, "step", trace=False)
        assert run.chains == expected["chains"]
        assert_same_figures(run.metrics, {k: expected[k] for k in run.metrics})
        assert_same_figures(run.statistics, {k: expected[k] for k in run.statistics})


def test_a_jam_of_one_chain_is_the_command_lines(cli_model):
    path, from_file, built, jammed, _ = cli_model
    fault = f"{jammed}.jam@{JAM_ONSET_S}"
    expected = cli("simulate", "--model", str(path), "--scenario", "step", "--fault", fault)
    for model in (from_file, built):
        run = ema.simulate(model, "step", trace=False, faults=[fault])
        assert_same_figures(run.mission, expected)
        assert run.metrics == expected["scenario"]
        assert run.chains == {c["chain"]: c["metrics"] for c in expected["chains"]}
        assert run.statistics["steps"] == expected["steps"]
    # Only the jammed chain pushes on a stop, and it stops the surface short of the 1 mm step.
    for chain in expected["chains"]:
        force = chain["faults"]["peak_jam_force_n"]
        assert (force is not None and force > 0) == (chain["chain"] == jammed), chain["chain"]
    assert expected["scenario"]["overshoot_percent"] < -10


def test_a_clearance_sweep_is_the_command_lines(cli_model):
    path, from_file, built, _, swept = cli_model
    # No clearance, the model's own, and a wide one.
    values = [0.0, from_file[swept], 5e-5]
    expected = cli("sweep", "--model", str(path), "--param", swept, "--values",
                   ",".join(repr(v) for v in values), "--scenario", "step", "--quiet")
    assert expected["param"] == swept
    for model in (from_file, built):
        rows = ema.sweep(model, swept, values, "step")
        assert [r[swept] for r in rows] == [r["value"] for r in expected["rows"]] == values
        for mine, theirs in zip(rows, expected["rows"]):
            assert mine["error"] is None
            assert_same_figures(mine, {k: v for k, v in theirs.items() if k != "value"})
    # The point at the model's own clearance is the model's step (its first chain's metrics).
    step = ema.simulate(from_file, "step", trace=False)
    assert_same_figures(step.metrics, {k: expected["rows"][1][k] for k in step.metrics})
    # A wider clearance in one chain lets the surface overshoot more.
    overshoots = [r["overshoot_percent"] for r in expected["rows"]]
    assert overshoots == sorted(overshoots) and overshoots[0] < overshoots[-1]


def test_a_mission_is_asked_for_and_its_options_act():
    pair = ema.Model.from_file(MODELS / "redundant_pair.toml")
    assert ema.simulate(pair, "step", trace=False).mission is None
    with pytest.raises(ema.EmaError, match=r"fault target` = rigth.jam.*did you mean `right`"):
        ema.simulate(pair, "step", faults=["rigth.jam@0.2"])
    with pytest.raises(ema.EmaError, match=r"the model has the chains left, right"):
        ema.simulate(pair, "step", faults=["jam@0.2"])
    with pytest.raises(ema.EmaError, match=r"option `faults` = right.jamm@0.2.*unknown kind"):
        ema.simulate(pair, "step", faults=["right.jamm@0.2"])
    with pytest.raises(ema.EmaError, match=r"a list of faults"):
        ema.simulate(pair, "step", faults="right.jam@0.2")
    with pytest.raises(ema.EmaError, match=r"`detection_threshold` = 0.001.*only in a mission"):
        ema.simulate(pair, "step", detection_threshold=1e-3)
    with pytest.raises(ema.EmaError, match=r"`repeat` = 2.*the step runs once"):
        ema.simulate(pair, "step", repeat=2)
    with pytest.raises(ema.EmaError, match=r"`drive_efficiency` = 1.5.*\(0, 1\]"):
        ema.simulate(pair, "step", faults=["right.jam@0.2"], drive_efficiency=1.5)
    # A mission without faults: the heating and the audit, no fault figures.
    path = str(MODELS / "redundant_pair.toml")
    run = ema.simulate(pair, "step", trace=False, mission=True)
    assert run.mission["faults"] is None and run.mission["thermal"] is not None
    assert_same_figures(run.mission, cli("simulate", "--model", path, "--scenario", "step",
                                         "--energy"))
    # The threshold acts: the jam's tracking error, short of the 1 mm step, crosses 0.1 mm.
    fault = f"right.jam@{JAM_ONSET_S}"
    late = ema.simulate(pair, "step", trace=False, faults=[fault])
    early = ema.simulate(pair, "step", trace=False, faults=[fault], detection_threshold=1e-4)
    assert late.mission["faults"]["detection_time_s"] is None
    assert 0 < early.mission["faults"]["detection_time_s"] < 0.1
    assert_same_figures(early.mission, cli("simulate", "--model", path, "--scenario", "step",
                                           "--fault", fault, "--detection-threshold", "1e-4"))
