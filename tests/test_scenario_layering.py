"""Scenario layering (``base:``): the shipped layered files load exactly the scenarios
they replaced, and a layer merges into its base the way Drake's yaml_load_typed does."""

import pickle

import pytest

from diagrams.scenario import (
    SCENARIO_DIR, Scenario, ScenarioError, load_scenario, load_scenario_from_string,
    scenario_as_dict)
from golden_scenarios import differences, load_reference

SHIPPED = tuple(sorted(path.stem for path in SCENARIO_DIR.glob("*.yaml")))


def test_every_shipped_scenario_has_frozen_values():
    assert set(SHIPPED) == set(load_reference())


@pytest.mark.parametrize("name", SHIPPED)
def test_layered_scenario_equals_the_full_file_it_replaced(name):
    # Every field, nested ones included, bit for bit and of the same type.
    assert differences(scenario_as_dict(load_scenario(name)), load_reference()[name]) == []


def test_the_variants_are_layers_of_high_gain():
    # The files state only their differences: a variant names its base.
    bases = {}
    for name in SHIPPED:
        text = (SCENARIO_DIR / f"{name}.yaml").read_text()
        lines = [line for line in text.splitlines() if line.startswith("base:")]
        bases[name] = lines[0].split(":", 1)[1].strip() if lines else None
    assert bases == {
        "default": "bent_knee_damped", "compensated": "high_gain",
        "middle_gain": "high_gain", "low_gain": "high_gain",
        "lagged_contact": "high_gain", "paper_contact": "lagged_contact",
        "cycle_candidate": "high_gain", "short_steps": "high_gain",
        "camera_60hz": "compensated", "bent_knee_spring": "high_gain",
        "bent_knee_paced": "bent_knee_spring", "bent_knee_centered": "bent_knee_paced",
        "bent_knee_damped": "bent_knee_centered", "bent_knee_damped_camera": "bent_knee_damped",
        "high_gain": None,
        "paper_exact": None}


def test_differences_sees_a_changed_leaf():
    reference = load_reference()["high_gain"]
    actual = scenario_as_dict(load_scenario("middle_gain"))
    assert "controller.kp[2]: 950.0 != 1100.0" in differences(
        actual, reference)
    actual["controller"]["kp"] = [20, 290, 1100]  # ints, not the floats loaded
    assert differences(actual, reference)[0].startswith("controller.kp[0]: 20 != 20.0")


def test_a_layer_merges_nested_keys_and_replaces_lists():
    base = load_scenario("high_gain")
    layered = load_scenario_from_string(
        "base: high_gain\n"
        "controller: {kp: [1.0, 2.0, 3.0], trunk_upright: {pitch_rad: 0.07}}\n"
        "joint_pd: {gains: {hips: {kp: 7.0}}}\n"
        "plant: {time_step: 5.0e-4}\n")
    # A list replaces the base's list whole.
    assert layered.controller.kp == [1.0, 2.0, 3.0]
    # A nested mapping updates only the keys it names (a part's config, a map entry).
    assert layered.controller.trunk_upright.pitch_rad == 0.07
    assert layered.controller.trunk_upright.enabled
    assert layered.joint_pd.gains["hips"].kp == 7.0
    assert layered.joint_pd.gains["hips"].kd == base.joint_pd.gains["hips"].kd == 60.0
    assert layered.joint_pd.gains["knees"] == base.joint_pd.gains["knees"]
    assert layered.controller.desired_head_lead_m == base.controller.desired_head_lead_m
    assert layered.controller.mode == "augmented"
    # Drake's MultibodyPlantConfig merges the same way.
    assert layered.plant.time_step == 5.0e-4
    assert layered.plant.discrete_contact_approximation == "sap"
    assert layered.initial == base.initial
    # The base itself is untouched.
    assert load_scenario("high_gain") == base


def test_multi_level_bases():
    # paper_contact -> lagged_contact -> high_gain.
    scenario = load_scenario("paper_contact")
    assert scenario.plant.discrete_contact_approximation == "lagged"
    assert scenario.gait.exchange_hold_updates == 1
    assert scenario.controller.kp == [20.0, 290.0, 1100.0]
    assert load_scenario("lagged_contact").gait.exchange_hold_updates == 0


def test_bases_given_as_paths_and_names_from_the_file(tmp_path):
    (tmp_path / "a.yaml").write_text("base: low_gain\njoint_pd: {gains: {hips: {kp: 3.0}}}\n")
    (tmp_path / "b.yaml").write_text("base: a.yaml\ngait: {exchange_hold_updates: 2}\n")
    scenario = load_scenario(str(tmp_path / "b.yaml"))
    assert scenario.controller.kp == [20.0, 290.0, 900.0]
    assert scenario.joint_pd.gains["hips"].kp == 3.0
    assert scenario.gait.exchange_hold_updates == 2
    # A layered file without a name is named after its file.
    assert scenario.name == "b"
    assert load_scenario("default").name == "default"


def test_a_cycle_of_bases_fails_naming_it(tmp_path):
    (tmp_path / "a.yaml").write_text("base: b.yaml\n")
    (tmp_path / "b.yaml").write_text("base: c.yaml\n")
    (tmp_path / "c.yaml").write_text("base: a.yaml\n")
    with pytest.raises(ScenarioError) as info:
        load_scenario(str(tmp_path / "a.yaml"))
    message = str(info.value)
    assert "cycle: a -> b -> c -> a" in message and "'base'" in message
    assert "\n" not in message
    (tmp_path / "self.yaml").write_text("base: self.yaml\n")
    with pytest.raises(ScenarioError, match="cycle: self -> self"):
        load_scenario(str(tmp_path / "self.yaml"))


@pytest.mark.parametrize("text,expected", [
    ("base: no_such_scenario\n", "scenario key 'base': unknown scenario 'no_such_scenario'"),
    ("base: missing.yaml\n", "scenario key 'base': scenario file 'missing.yaml' not found"),
    ("base: [high_gain]\n", "scenario key 'base': expected a scenario name"),
    ("base: 3\n", "scenario key 'base': expected a scenario name"),
])
def test_a_bad_base_fails_naming_it(text, expected):
    with pytest.raises(ScenarioError) as info:
        load_scenario_from_string(text)
    assert expected in str(info.value) and "\n" not in str(info.value)


@pytest.mark.parametrize("text,key", [
    ("base: high_gain\ncontroller: {kpp: 1}\n", "controller.kpp"),
    ("base: high_gain\nbogus: 1\n", "bogus"),
    ("base: high_gain\nplant: {time_stepp: 1.0e-3}\n", "plant.time_stepp"),
    ("base: high_gain\nplant: {time_step: fast}\n", "plant.time_step"),
    ("base: high_gain\nplant: {time_step: 0.0}\n", "plant.time_step"),
    ("base: high_gain\nplant: {discrete_contact_approximation: magic}\n",
     "plant.discrete_contact_approximation"),
    ("base: high_gain\ncontroller: {kp: [20, 290, -1]}\n", "controller.kp[2]"),
])
def test_bad_keys_and_values_in_a_layer_name_the_key(text, key):
    with pytest.raises(ScenarioError) as info:
        load_scenario_from_string(text)
    assert f"'{key}'" in str(info.value) and "\n" not in str(info.value)


def test_a_bad_base_file_is_named(tmp_path):
    (tmp_path / "bad_base.yaml").write_text("controller: {kp: [1, 2]}\n")
    (tmp_path / "top.yaml").write_text("base: bad_base.yaml\n")
    with pytest.raises(ScenarioError) as info:
        load_scenario(str(tmp_path / "top.yaml"))
    assert str(info.value).startswith("top.yaml: ")
    assert "'controller.kp'" in str(info.value)
    # An invalid value in the base that the layer overrides is judged on the result.
    (tmp_path / "fixed.yaml").write_text("base: bad_base.yaml\ncontroller: {kp: [1, 2, 3]}\n")
    assert load_scenario(str(tmp_path / "fixed.yaml")).controller.kp == [1.0, 2.0, 3.0]


def test_scenarios_compare_and_pickle_by_value():
    scenario = load_scenario("lagged_contact")
    again = pickle.loads(pickle.dumps(scenario))
    assert isinstance(again, Scenario) and again == scenario
    assert again.plant.discrete_contact_approximation == "lagged"
    assert again.plant is not scenario.plant
    assert load_scenario("high_gain") != scenario
