"""The one-key-at-a-time sweep (``vls-sweep --alone``) without walks: its values, runs and region.

The end-to-end run (workers, table, figures, resume) is in test_sweep_cli.py.
"""

import pytest

from diagrams.scenario import load_scenario
from diagrams.sweep import SweepError, SweepSpec, alone_values, resolve_keys
from diagrams.sweep_figures import alone_region


@pytest.fixture(scope="module")
def resolved():
    keys = ["controller.kp[2]", "controller.swing_leg_planner.duration_s",
            "controller.swing_leg_planner.speed_gain_s", "initial.forward_speed_mps",
            "controller.mode", "logging.log_period_s"]
    return resolve_keys(keys, load_scenario("bent_knee_centered"))


def test_a_percentage_is_the_base_value_times_one_minus_and_plus_it(resolved):
    assert resolved["controller.swing_leg_planner.duration_s"].base_value == 0.75
    assert alone_values(resolved["controller.swing_leg_planner.duration_s"], "+-10%") == [0.675, 0.825]
    assert alone_values(resolved["controller.swing_leg_planner.duration_s"], "±20 %") == [0.6, 0.9]
    # Rounded to 10 significant digits: 0.2 x 1.1 is 0.22000000000000003 in floating point.
    assert 0.2 * (1.0 + 0.1) != 0.22
    assert alone_values(resolved["controller.swing_leg_planner.speed_gain_s"], "+-10%") == [0.18, 0.22]
    assert alone_values(resolved["controller.kp[2]"], "+-10%") == [990.0, 1210.0]
    assert alone_values(resolved["controller.kp[2]"], "700,1500") == [700.0, 1500.0]


def test_bad_alone_values_name_what_is_wrong(resolved):
    with pytest.raises(SweepError, match="give its values"):
        alone_values(resolved["controller.mode"], "+-10%")
    assert alone_values(resolved["controller.mode"], "paper") == ["paper"]
    with pytest.raises(SweepError, match="is the base value"):
        alone_values(resolved["controller.mode"], "augmented")
    with pytest.raises(SweepError, match=r"\(0, 100\)"):
        alone_values(resolved["controller.kp[2]"], "+-0%")
    with pytest.raises(SweepError, match="expected KEY=V1,V2"):
        alone_values(resolved["controller.kp[2]"], "")


def test_runs_are_the_centre_then_each_value_alone_and_the_spec_round_trips():
    spec = SweepSpec(base="default", duration_s=1.0, sets=[("ground_friction", 0.8)],
                     alone=[("controller.kp[2]", [990.0, 1210.0]), ("controller.mode", ["paper"])])
    assert spec.swept_keys() == ["controller.kp[2]", "controller.mode"]
    assert spec.runs() == [
        {"run_id": 0, "overrides": {"ground_friction": 0.8}},
        {"run_id": 1, "overrides": {"ground_friction": 0.8, "controller.kp[2]": 990.0}},
        {"run_id": 2, "overrides": {"ground_friction": 0.8, "controller.kp[2]": 1210.0}},
        {"run_id": 3, "overrides": {"ground_friction": 0.8, "controller.mode": "paper"}}]
    assert SweepSpec.from_json(spec.to_json()) == spec
    # A sweep.json written before --alone existed reads as a sweep without it.
    old = {k: v for k, v in SweepSpec(base="default", duration_s=1.0,
                                      grid=[("ground_friction", [0.5, 0.6])]).to_json().items()
           if k != "alone"}
    assert SweepSpec.from_json(old).alone == [] and len(SweepSpec.from_json(old).runs()) == 2
    with pytest.raises(SweepError, match="exclude"):
        SweepSpec(base="default", duration_s=1.0, grid=[("ground_friction", [0.5])],
                  alone=[("controller.kp[2]", [990.0])]).runs()


def _row(run_id, key_values, fell):
    return {"run_id": run_id, **key_values, "fell": fell, "error": ""}


def test_the_region_stops_at_the_first_value_out_that_falls(resolved):
    spec = SweepSpec(base="bent_knee_centered", duration_s=30.0, alone=[
        ("controller.swing_leg_planner.duration_s", [0.675, 0.6, 0.825, 0.9]),
        ("initial.forward_speed_mps", [0.4]),
        ("controller.mode", ["paper"])])
    base = {"controller.swing_leg_planner.duration_s": 0.75, "initial.forward_speed_mps": 0.435,
            "controller.mode": "augmented"}
    outcomes = [("controller.swing_leg_planner.duration_s", 0.675, False),
                ("controller.swing_leg_planner.duration_s", 0.6, False),
                ("controller.swing_leg_planner.duration_s", 0.825, True),   # the first out: falls
                ("controller.swing_leg_planner.duration_s", 0.9, False),    # beyond a fall: not counted
                ("initial.forward_speed_mps", 0.4, True),
                ("controller.mode", "paper", True)]
    rows = [_row(0, base, False)]
    for i, (key, value, fell) in enumerate(outcomes, start=1):
        rows.append(_row(i, {**base, key: value}, fell))
    assert resolved["initial.forward_speed_mps"].base_value == 0.435
    region = {e["key"]: e for e in alone_region(spec, resolved, rows)}
    path = region["controller.swing_leg_planner.duration_s"]
    assert (path["falls_below"], path["down_to"], path["up_to"], path["falls_above"]) == (
        None, 0.6, 0.75, 0.825)
    start = region["initial.forward_speed_mps"]
    assert (start["falls_below"], start["down_to"], start["up_to"], start["falls_above"]) == (
        0.4, 0.435, 0.435, None)
    assert region["controller.mode"]["walks"] == {"paper": False} and "down_to" not in region["controller.mode"]
    # A centre that falls: no region along any key.
    rows[0] = _row(0, base, True)
    for e in alone_region(spec, resolved, rows):
        assert all(e.get(k) is None for k in ("down_to", "up_to", "falls_below", "falls_above"))
