"""The disturbance studies of ``vls-sweep --study``: ``push``, ``terrain``, ``payload``.

What each fills (its grid, its fixed keys, every run a valid scenario with the
disturbance the study means, computed here independently of diagrams/studies.py),
the keys into a list of groups and a vector element (``pushes[0].force_n[0]`` on
a base without a push), the edges of table.md on rows made up here, and a tiny run
of each: the push study on a 2-worker LocalCluster (its rows equal the same walk
simulated here), terrain and payload in this process through the worker's own
function and the figure writer.
"""

import json
import math

import numpy as np
import pandas as pd
import pytest

pytest.importorskip("diagrams.simulate", reason="diagrams/simulate.py (simulate_walk) not on this branch yet")

from diagrams.scenario import dump_scenario, load_scenario  # noqa: E402
from diagrams.studies import PUSH_DURATION_S, STUDIES, axis_for  # noqa: E402
from diagrams.sweep import (  # noqa: E402
    OUTCOME_COLUMNS, SweepSpec, resolve_key, row_from_walk, run_task, scenario_for_run,
    walk_arrays_with_drm)
from diagrams.sweep_cli import RUNS_FILE, SWEEP_FILE, _parser, build_spec, main  # noqa: E402
from diagrams.sweep_figures import walk_edges, write_figures  # noqa: E402


def _spec(study: str, *extra, base="high_gain"):
    args = _parser().parse_args(["--base", base, "--study", study, "--duration", "15",
                                 "--out", "unused", *extra])
    scenario = load_scenario(base)
    spec, resolved = build_spec(args, scenario)
    return spec, resolved, scenario


def _scenarios(study: str, base="high_gain"):
    spec, resolved, scenario = _spec(study, base=base)
    return [(run, scenario_for_run(scenario, resolved, run["overrides"])) for run in spec.runs()]


# ---------------------------------------------------------------- what each study fills
def test_push_study_fills_impulse_times_phase_with_a_fixed_push_on_the_pelvis():
    spec, _, _ = _spec("push")
    (row_key, phases), (col_key, forces) = spec.grid
    assert (row_key, col_key) == ("pushes[0].phase", "pushes[0].force_n[0]")
    np.testing.assert_allclose(phases, np.arange(10) / 10, atol=1e-12)
    impulses = np.array(forces) * PUSH_DURATION_S
    expected = np.r_[np.arange(-40, 0, 5), np.arange(5, 45, 5)]
    np.testing.assert_allclose(impulses, expected, atol=1e-9)  # forward and backward, 0 left out
    assert PUSH_DURATION_S == 0.1
    fixed = dict(spec.sets)
    assert fixed["pushes[0].body"] == "waist" and fixed["pushes[0].step"] == 6
    assert fixed["pushes[0].duration_s"] == 0.1
    # The impulse axis: force x duration.
    assert axis_for(col_key, STUDIES["push"], spec.sets).scale == pytest.approx(0.1)
    spec2, _, _ = _spec("push", "--set", "pushes[0].duration_s=0.2")
    assert axis_for(col_key, STUDIES["push"], spec2.sets).scale == pytest.approx(0.2)


def test_every_push_run_has_one_push_of_the_study_and_the_base_is_untouched():
    base = load_scenario("high_gain")
    assert base.pushes == []
    runs = _scenarios("push")
    assert len(runs) == 160
    for run, scenario in runs:
        (push,) = scenario.pushes
        force = run["overrides"]["pushes[0].force_n[0]"]
        assert push.force_n == [force, 0.0, 0.0] and push.point_m == [0.0, 0.0, 0.0]
        assert push.body == "waist" and push.duration_s == 0.1 and push.start_time_s == 0.0
        assert push.step == 6 and push.phase == run["overrides"]["pushes[0].phase"]
        # Everything else is the base's.
        scenario.pushes = []
        assert dump_scenario(scenario) == dump_scenario(base)
    assert base.pushes == []  # the runs copied it


def test_a_base_with_a_push_has_its_first_push_replaced_whole(tmp_path):
    path = tmp_path / "pushed.yaml"
    path.write_text("base: high_gain\npushes:\n"
                    "  - {body: head, force_n: [5, 7, 9], point_m: [0.1, 0, 0], duration_s: 0.3,"
                    " start_time_s: 2.0}\n"
                    "  - {body: upper_body, force_n: [0, 0, -20], duration_s: 0.2, step: 3, phase: 0.5}\n")
    for run, scenario in _scenarios("push", base=str(path))[:3]:
        first, second = scenario.pushes
        assert (first.body, first.force_n[1:], first.point_m, first.duration_s, first.start_time_s,
                first.step) == ("waist", [0.0, 0.0], [0.0, 0.0, 0.0], 0.1, 0.0, 6)
        assert second.body == "upper_body" and second.force_n == [0.0, 0.0, -20.0]


def test_terrain_study_fills_friction_times_slope_in_degrees():
    spec, resolved, _ = _spec("terrain")
    (row_key, frictions), (col_key, slopes) = spec.grid
    assert (row_key, col_key) == ("ground_friction", "ground_slope_rad")
    np.testing.assert_allclose(frictions, [0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0], atol=1e-12)
    np.testing.assert_allclose(np.degrees(slopes), np.arange(-5, 6), atol=1e-9)
    assert axis_for(col_key, STUDIES["terrain"]).scale * slopes[-1] == pytest.approx(5.0)
    # The base's point (friction 0.7, level ground) is a cell of the grid.
    assert resolved["ground_friction"].base_value in frictions and 0.0 in slopes
    runs = _scenarios("terrain")
    assert len(runs) == 88
    for run, scenario in runs:
        assert scenario.ground_friction == run["overrides"]["ground_friction"]
        assert scenario.ground_slope_rad == run["overrides"]["ground_slope_rad"]


def test_payload_study_fills_height_on_the_trunk_times_mass():
    spec, _, _ = _spec("payload")
    (row_key, heights), (col_key, masses) = spec.grid
    assert (row_key, col_key) == ("payload.height_m", "payload.mass_kg")
    np.testing.assert_allclose(masses, [2.5, 5, 7.5, 10, 12.5, 15], atol=1e-12)
    # Each trunk segment carries one (docs/disturbances.md: lower 0-0.1 m,
    # middle 0.1-0.2 m, upper 0.2-0.61 m above the pelvis), none above the neck.
    assert min(heights) > 0 and max(heights) < 0.61
    assert any(h < 0.1 for h in heights) and any(0.1 < h < 0.2 for h in heights)
    assert dict(spec.sets) == {"payload.forward_m": 0.0, "payload.radius_m": 0.1}
    for run, scenario in _scenarios("payload"):
        assert scenario.payload.mass_kg == run["overrides"]["payload.mass_kg"] > 0
        assert scenario.payload.height_m == run["overrides"]["payload.height_m"]


def test_a_coarser_axis_replaces_the_studys_and_keeps_its_sets():
    spec, _, _ = _spec("push", "--grid", "pushes[0].phase=0.25,0.75",
                       "--grid", "pushes[0].force_n[0]=-200,200")
    assert spec.grid == [("pushes[0].phase", [0.25, 0.75]), ("pushes[0].force_n[0]", [-200.0, 200.0])]
    assert dict(spec.sets)["pushes[0].step"] == 6
    assert [r["run_id"] for r in spec.runs()] == [0, 1, 2, 3]


# ---------------------------------------------------------------- keys into a list of groups
def test_keys_into_a_new_list_element_and_a_vector_element():
    base = load_scenario("high_gain")
    key = resolve_key("pushes[0].force_n[0]", base)
    assert key.path == ("pushes", 0, "force_n", 0) and key.value_type is float
    assert key.base_value == 0.0  # a new push's default
    assert resolve_key("pushes[0].body", base).value_type is str
    assert resolve_key("pushes[0].step", base).value_type is int


@pytest.mark.parametrize("extra, fragment", [
    (["--grid", "pushes[1].phase=0.1,0.2"], "'pushes[1].phase': index 1 out of range"),
    (["--grid", "pushes[0].force_n[3]=1,2"], "'pushes[0].force_n[3]': index 3 out of range"),
    (["--grid", "pushes[0].forse_n[0]=1,2"], "unknown key 'forse_n' in 'pushes[0]'"),
    (["--grid", "pushes[0].force_n=1,2"], "'pushes[0].force_n' is a list"),
    (["--grid", "pushes[0]=1,2"], "'pushes[0]' is a group"),
    (["--grid", "pushes[0].step=1,x"], "'pushes[0].step': 'x' is not an integer"),
    # A phase without a step is refused by the scenario's validation, naming the key.
    (["--grid", "pushes[0].phase=0.1,0.2"], "'pushes[0].phase': needs step >= 1"),
    (["--study", "push", "--set", "pushes[0].duration_s=0"], "'pushes[0].duration_s': must be > 0"),
    (["--study", "push", "--grid", "pushes[0].phase=0.5,1.0"], "'pushes[0].phase'"),
    (["--study", "terrain", "--grid", "ground_slope_rad=0,0.6"], "ground_slope_rad"),
    (["--study", "payload", "--grid", "payload.mass_kg=5,-1"], "payload.mass_kg"),
])
def test_bad_push_keys_are_refused_naming_them(tmp_path, capsys, extra, fragment):
    out = tmp_path / "out"
    assert main(["--base", "high_gain", "--duration", "1", *extra, "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: ") and fragment in err[0], err
    assert not out.exists()


# ---------------------------------------------------------------- edges of table.md
def test_walk_edges_go_out_from_the_marked_point_to_the_first_fall():
    spec = SweepSpec(base="high_gain", duration_s=10, study="push",
                     sets=list(STUDIES["push"].sets),
                     grid=[("pushes[0].phase", [0.0, 0.5]),
                           ("pushes[0].force_n[0]", [-300.0, -200.0, -100.0, 100.0, 200.0, 300.0])])
    resolved = {k: resolve_key(k, load_scenario("high_gain"))
                for k in ["pushes[0].phase", "pushes[0].force_n[0]"]}
    walked = {0.0: [False, True, True, True, False, True],   # 300 walks again past a fall at 200
              0.5: [False, False, False, True, True, True]}
    rows = [{"run_id": i, "pushes[0].phase": p, "pushes[0].force_n[0]": f, "fell": not w, "error": ""}
            for i, (p, f, w) in enumerate((p, f, w) for p in walked
                                          for f, w in zip(spec.grid[1][1], walked[p]))]
    edges = walk_edges(spec, resolved, rows)
    assert edges == [
        {"row": 0.0, "down_to": -200.0, "falls_below": -300.0, "up_to": 100.0, "falls_above": 200.0},
        {"row": 0.5, "down_to": None, "falls_below": -100.0, "up_to": 300.0, "falls_above": None}]


# ---------------------------------------------------------------- tiny runs
@pytest.fixture(scope="module")
def push_sweep(tmp_path_factory):
    # The push of the first step (0.684 s into the walk) at phase 0.2, so that
    # 1.2 s runs see it: about 0.82-0.92 s.
    out = tmp_path_factory.mktemp("push") / "push"
    code = main(["--base", "high_gain", "--study", "push", "--set", "pushes[0].step=1",
                 "--grid", "pushes[0].phase=0.2", "--grid", "pushes[0].force_n[0]=-300,300",
                 "--duration", "1.2", "--workers", "2", "--quiet", "--out", str(out)])
    assert code == 0
    return out, pd.read_parquet(out / RUNS_FILE), json.loads((out / SWEEP_FILE).read_text())


def test_tiny_push_study_on_two_workers_rows_and_figures(push_sweep):
    out, table, sweep = push_sweep
    assert list(table.columns[:4]) == ["run_id", "overrides", "pushes[0].phase", "pushes[0].force_n[0]"]
    assert list(table["pushes[0].force_n[0]"]) == [-300.0, 300.0]
    assert (table["error"] == "").all()
    overrides = json.loads(table["overrides"][1])
    assert overrides["pushes[0].step"] == 1 and overrides["pushes[0].duration_s"] == 0.1
    assert sweep["spec"]["study"] == "push" and sweep["engine"]["workers"] == 2
    for name in ("map_survival.png", "map_steps.png", "map_step_length.png", "map_speed.png"):
        assert (out / name).read_bytes()[:4] == b"\x89PNG", name
    text = (out / "table.md").read_text()
    assert "impulse along the walk" in text and "walks down to" in text
    # Backward and forward pushes of 30 N s give two different walks.
    assert table["mean_waist_height_m"][0] != table["mean_waist_height_m"][1]


def test_tiny_push_study_row_equals_the_same_walk_simulated_here(push_sweep):
    from diagrams.scenario import PushConfig
    from diagrams.simulate import simulate_walk

    _, table, _ = push_sweep
    scenario = load_scenario("high_gain")
    scenario.pushes = [PushConfig(body="waist", force_n=[300.0, 0.0, 0.0], duration_s=0.1,
                                  step=1, phase=0.2)]
    result = simulate_walk(scenario, 1.2)
    here = row_from_walk(walk_arrays_with_drm(result), result.summary, drm=False)
    there = table.iloc[1].to_dict()
    for column in OUTCOME_COLUMNS:
        if column == "wall_s":
            continue
        a, b = here[column], there[column]
        if a is None or (isinstance(a, float) and math.isnan(a)):
            assert b is None or b is pd.NA or (isinstance(b, float) and math.isnan(b)), column
        else:
            assert a == b, column


@pytest.mark.parametrize("study, extra", [
    ("terrain", ["--grid", "ground_friction=0.4", "--grid", "ground_slope_rad=-0.0872664626,0.0872664626"]),
    ("payload", ["--grid", "payload.height_m=0.45", "--grid", "payload.mass_kg=2.5,15"]),
])
def test_tiny_terrain_and_payload_studies_in_process(tmp_path, study, extra):
    spec, resolved, base = _spec(study, *extra)
    spec.duration_s = 0.6
    rows = {}
    for run in spec.runs():
        scenario = scenario_for_run(base, resolved, run["overrides"])
        row = run_task({"run_id": run["run_id"], "scenario_yaml": dump_scenario(scenario),
                        "duration_s": spec.duration_s})
        rows[run["run_id"]] = {**row, **run["overrides"]}
    assert [r["error"] for r in rows.values()] == ["", ""]
    # The two values reach the walks: they differ.
    assert rows[0]["mean_waist_height_m"] != rows[1]["mean_waist_height_m"]
    written = write_figures(tmp_path, spec, resolved, rows)
    assert "map_survival.png" in written and "table.md" in written
    text = (tmp_path / "table.md").read_text()
    assert f"Study {study}" in text and "walks up to" in text


def test_waist_height_is_measured_above_the_sloped_ground():
    """mean_waist_height_m on a slope: the height above the ground under the waist, not the world z."""
    from diagrams.sweep import _height_above_ground

    slope = math.radians(4.0)
    x = np.linspace(-0.5, 6.0, 7)
    p_W = np.column_stack([x, np.zeros_like(x), 0.85 + x * math.tan(slope)])
    np.testing.assert_allclose(_height_above_ground(p_W, slope), 0.85, atol=1e-12)
    # Level ground: the world z itself, the same bits.
    np.testing.assert_array_equal(_height_above_ground(p_W, 0.0), p_W[:, 2])


# ---------------------------------------------------------------- two new list elements
@pytest.mark.parametrize("order", [("pushes[0]", "pushes[1]"), ("pushes[1]", "pushes[0]")])
def test_keys_together_add_two_pushes_to_a_base_without_any(order):
    """pushes[1] is refused alone on a base without pushes, accepted with pushes[0] (any order)."""
    from diagrams.sweep import SweepError, resolve_keys

    base = load_scenario("high_gain")
    assert base.pushes == []
    with pytest.raises(SweepError, match=r"'pushes\[1\]\.step': index 1 out of range"):
        resolve_keys(["pushes[1].step"], base)
    first, second = order
    keys = [f"{first}.step", f"{first}.force_n[0]", f"{second}.step", f"{second}.force_n[0]"]
    resolved = resolve_keys(keys, base)
    assert list(resolved) == keys and base.pushes == []  # the base is not changed
    values = {"pushes[0].step": 3, "pushes[0].force_n[0]": 100.0,
              "pushes[1].step": 7, "pushes[1].force_n[0]": -150.0}
    scenario = scenario_for_run(base, resolved, {k: values[k] for k in keys})
    assert [(p.step, p.force_n[0]) for p in scenario.pushes] == [(3, 100.0), (7, -150.0)]
    # Both pushes keep the defaults of the fields no key names.
    assert [p.body for p in scenario.pushes] == ["waist", "waist"]
