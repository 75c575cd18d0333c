"""Typed scenario: every shipped file loads, round-trips and steps; bad files rejected naming the key."""

import dataclasses
import subprocess
import sys

import pytest

from diagrams.scenario import (
    MOVED_KEYS, SCENARIO_DIR, Scenario, ScenarioError, dump_scenario, load_scenario,
    load_scenario_from_string, scenario_as_dict)
from systems.vls_controller import VlsControllerConfig

SHIPPED = tuple(sorted(path.stem for path in SCENARIO_DIR.glob("*.yaml")))


def test_the_documented_scenarios_are_shipped():
    assert set(SHIPPED) >= {"default", "high_gain", "middle_gain", "low_gain", "paper_exact",
                            "short_steps", "lagged_contact", "paper_contact"}


@pytest.mark.parametrize("name", SHIPPED)
def test_shipped_scenarios_load_and_round_trip(name):
    scenario = load_scenario(name)
    assert isinstance(scenario, Scenario)
    again = load_scenario_from_string(dump_scenario(scenario))
    assert again == scenario
    assert scenario_as_dict(again) == scenario_as_dict(scenario)


def test_paper_gains_and_modes():
    assert load_scenario("default").controller.kp == [20.0, 290.0, 1100.0]
    assert load_scenario("high_gain").controller.kp == [20.0, 290.0, 1100.0]
    assert load_scenario("middle_gain").controller.kp == [20.0, 290.0, 950.0]
    assert load_scenario("low_gain").controller.kp == [20.0, 290.0, 900.0]
    paper = load_scenario("paper_exact").controller
    assert paper.mode == "paper"
    assert (paper.hip_feedforward_amplitude_nm, paper.waist_feedforward_amplitude_nm,
            paper.feedforward_period_s, paper.control_period_s) == (20.0, 50.0, 1.85, 3e-3)


def test_every_field_is_commented():
    # Every dataclass field carries a comment line right above it in the source.
    import inspect

    import diagrams.scenario as module
    import systems.controller_parts as parts_module
    import systems.joint_pd as joint_pd_module
    import systems.vls_controller as controller_module
    import systems.vls_law as law_module

    checked = 0
    for mod in (module, controller_module, law_module, parts_module, joint_pd_module):
        for obj in vars(mod).values():
            if not (dataclasses.is_dataclass(obj) and isinstance(obj, type)):
                continue
            if obj.__module__ != mod.__name__ or obj.__name__.startswith("_"):
                continue
            class_source = inspect.getsource(obj).splitlines()
            # The fields the class declares itself (inherited ones: in their own class).
            for name in vars(obj).get("__annotations__", {}):
                line = next(i for i, text in enumerate(class_source)
                            if text.strip().startswith(f"{name}:"))
                assert class_source[line - 1].strip().startswith("#"), f"{obj.__name__}.{name}"
                checked += 1
    assert checked > 100


@pytest.mark.parametrize("text,key", [
    ("controller: {kpp: [1, 2, 3]}", "controller.kpp"),
    ("bogus: 1", "bogus"),
    ("controller: {kp: abc}", "controller.kp"),
    ("controller: {kp: [1, x, 2]}", "controller.kp[1]"),
    ("plant: {time_step: fast}", "plant.time_step"),
    ("plant_time_step_s: 0.001", "plant_time_step_s"),
    ("plant: {contact_model: springs}", "plant.contact_model"),
    ("initial: {knee_flexion_rad: true}", "initial.knee_flexion_rad"),
    ("controller: {mode: 3}", "controller.mode"),
    ("controller: {kp: [20, 290, -1100]}", "controller.kp[2]"),
    ("controller: {kp: [20, 290]}", "controller.kp"),
    ("controller: {mode: magic}", "controller.mode"),
    ("controller: {desired_head_rule: teleport}", "controller.desired_head_rule"),
    ("controller: {assumed_ground: bumpy}", "controller.assumed_ground"),
    ("pose_sensor: {latency_s: 0.01}", "pose_sensor.latency_s"),
    ("pose_sensor: {sample_period_s: 0.01, latency_s: 0.015}", "pose_sensor.latency_s"),
    ("plant: {time_step: -0.001}", "plant.time_step"),
    ("plant: {discrete_contact_approximation: magic}", "plant.discrete_contact_approximation"),
    ("controller: {knee_pd: {extend_reference: hips}}", "controller.knee_pd.extend_reference"),
    ("controller: {swing_ankle_level: {kp: -1.0}}", "controller.swing_ankle_level.kp"),
    ("controller: {support_knee_spring: {stiffness_nm_per_rad: -1.0}}",
     "controller.support_knee_spring.stiffness_nm_per_rad"),
    ("controller: {head_speed_damping: {speed_filter_time_constant_s: -0.01}}",
     "controller.head_speed_damping.speed_filter_time_constant_s"),
    ("controller: {swing_ankle_level: {kpp: 1.0}}", "controller.swing_ankle_level.kpp"),
    ("controller: {sole_clip: {enabled: 1}}", "controller.sole_clip.enabled"),
    ("controller: {gravity_compensation: {fraction: 1.5}}",
     "controller.gravity_compensation.fraction"),
    ("joint_pd: {gains: {left_knee: {kp: -1.0}}}", "joint_pd.gains.left_knee.kp"),
    ("joint_pd: {gains: {knees: {kd: fast}}}", "joint_pd.gains.knees.kd"),
    ("joint_pd: {gains: {elbows: {kp: 1.0}}}", "joint_pd.gains.elbows"),
    ("joint_pd: {gains: {knees: [1, 2]}}", "joint_pd.gains.knees"),
    ("joint_pd: {gains: {knees: {kp: 1.0}, left_knee: {kp: 2.0}}}", "joint_pd.gains.left_knee"),
    ("controller: {trunk_upright: {enabled: true}}", "controller.trunk_upright.enabled"),
    ("controller: {knee_pd: {enabled: true}}\njoint_pd: {gains: {left_knee: {kp: 1.0}}}",
     "controller.knee_pd.enabled"),
    ("gait: {exchange_load_share: 1.5}", "gait.exchange_load_share"),
    ("gait: {exchange_load_share: 0}", "gait.exchange_load_share"),
    ("gait: {exchange_hold_updates: -1}", "gait.exchange_hold_updates"),
])
def test_bad_scenarios_name_the_key(text, key):
    with pytest.raises(ScenarioError) as info:
        load_scenario_from_string(text)
    assert f"'{key}'" in str(info.value)
    assert "\n" not in str(info.value)


def test_bad_file_and_unknown_name(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("controller:\n  kp: [20, 290, -5]\n")
    with pytest.raises(ScenarioError, match=r"bad.yaml: scenario key 'controller.kp\[2\]'"):
        load_scenario(str(bad))
    with pytest.raises(ScenarioError, match="unknown scenario 'nope'"):
        load_scenario("nope")
    assert (SCENARIO_DIR / "default.yaml").is_file()


def test_cli_rejects_bad_scenario_cleanly(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("controller: {kpp: 1}\n")
    out = tmp_path / "out"
    result = subprocess.run(
        [sys.executable, "-m", "diagrams.walk_cli", "--scenario", str(bad), "--duration", "1",
         "--out", str(out)], capture_output=True, text=True)
    assert result.returncode == 2
    assert result.stderr.strip().splitlines() == [
        "error: bad.yaml: scenario key 'controller.kpp': unknown key"]
    assert not out.exists()
    out.mkdir()
    result = subprocess.run(
        [sys.executable, "-m", "diagrams.walk_cli", "--duration", "1", "--out", str(out)],
        capture_output=True, text=True)
    assert result.returncode == 2 and "exists" in result.stderr and "--force" in result.stderr


@pytest.mark.parametrize("name", SHIPPED)
def test_shipped_scenarios_build_and_step(name):
    """Every shipped scenario builds its diagram and walks its first 0.1 s: the
    robot starts on both feet (no fall reason), the state stays finite and moves."""
    import numpy as np
    from pydrake.systems.analysis import Simulator

    from diagrams.walking import build_walking_diagram

    scenario = load_scenario(name)
    diagram, handles = build_walking_diagram(scenario)
    simulator = Simulator(diagram)
    root = simulator.get_mutable_context()
    handles.set_initial_state(root)
    simulator.AdvanceTo(0.1)
    plant_context = handles.plant.GetMyContextFromRoot(root)
    x = handles.plant.GetPositionsAndVelocities(plant_context, handles.humanoid.model_instance)
    assert np.all(np.isfinite(x))
    assert np.abs(x - handles.initial_state).max() > 1e-4
    report = handles.gait_state.GetOutputPort("gait_report").Eval(
        handles.gait_state.GetMyContextFromRoot(root))
    assert report.state != "fallen" and report.fallen_reason == ""
    assert report.evidence[report.support_side].in_contact


@pytest.mark.parametrize("old", sorted(MOVED_KEYS))
def test_an_old_flat_controller_key_says_where_it_moved(old):
    """Each key of the old flat controller section is refused with one line naming it and
    its new place, whatever its value (a switch, a gain, a list)."""
    name = old.split(".", 1)[1]
    for value in ("true", "1.0", "[left_elbow]"):
        with pytest.raises(ScenarioError) as info:
            load_scenario_from_string(f"base: high_gain\ncontroller:\n  {name}: {value}\n")
        message = str(info.value)
        assert f"scenario key '{old}': moved to '{MOVED_KEYS[old]}'" in message
        assert "\n" not in message


def test_the_migration_table_points_at_real_keys():
    """Every new place is a key of the new schema (a sweepable leaf, or the driver's map and
    its posture group); no old key is still a leaf of the controller."""
    from diagrams.sweep import resolve_key

    base = load_scenario("high_gain")
    for old, new in MOVED_KEYS.items():
        target = new.split(" ")[0]
        if target in ("joint_pd.gains", "joint_pd.gains.posture"):
            assert "posture" in base.joint_pd.gains
            continue
        assert resolve_key(target, base).key == target, old
    leaves = {f.name for f in dataclasses.fields(VlsControllerConfig)}
    for old in MOVED_KEYS:
        name = old.split(".", 1)[1]
        # Only a part's own name survives, as a mapping (the part's config).
        assert name not in leaves or dataclasses.is_dataclass(getattr(base.controller, name))
    assert len(MOVED_KEYS) == 49  # the old section's 62 fields less the law's 13


def test_mode_paper_ignores_the_parts_and_the_joint_pd_driver():
    from diagrams.walking import build_walking_diagram

    scenario = load_scenario_from_string("base: high_gain\ncontroller: {mode: paper}\n")
    assert scenario.joint_pd.joint_gains() and scenario.controller.knee_pd.enabled
    assert not any(vars(part).get("enabled") for part in
                   vars(scenario.controller.parts_config()).values())
    _, handles = build_walking_diagram(scenario)
    assert handles.pd_joints == ()
    plant = handles.plant
    assert not any(plant.get_joint_actuator(i).has_controller()
                   for i in plant.GetJointActuatorIndices())
    _, augmented = build_walking_diagram(load_scenario("high_gain"))
    assert len(augmented.pd_joints) == 14


@pytest.mark.parametrize("part, freed", [
    ("knee_pd", {"left_knee", "right_knee"}),
    ("trunk_upright", {"left_hip", "right_hip"}),
])
def test_a_part_switched_off_frees_its_joints_from_the_driver(part, freed):
    """The hips' and knees' driver gains are trunk_upright's and knee_pd's PDs: with the
    part off its joints get no PD (not a PD holding them at their initial angles)."""
    from diagrams.walking import build_walking_diagram

    _, on = build_walking_diagram(load_scenario("high_gain"))
    # (The swing-leg planner drives its targets through both PDs: off too.)
    scenario = load_scenario_from_string(
        f"base: high_gain\ncontroller: {{{part}: {{enabled: false}}, "
        f"swing_leg_planner: {{enabled: false}}}}\n")
    _, off = build_walking_diagram(scenario)
    assert freed <= set(on.pd_joints)
    assert set(off.pd_joints) == set(on.pd_joints) - freed
    plant = off.plant
    for name in freed:
        assert not plant.GetJointActuatorByName(name, off.humanoid.model_instance).has_controller()
