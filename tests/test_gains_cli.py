"""`vls-gains`: three gains in parallel processes, gains.json and the figures.

A short horizon (the walks only begin); the statistics in gains.json are
recomputed here from the logged DRM vectors written next to them. The
default run is the ``default`` scenario at the paper's three lifting gains
(``--base``, its Kz overridden); ``--scenarios`` runs scenario files as they
are, their gains checked against the files.
"""

import dataclasses
import json
import pickle
import subprocess
import sys

import numpy as np
import pytest

from diagrams.gains_cli import (
    FIGURE_FILES, GAIN_SCENARIOS, PAPER_GAINS, _parser, gain_runs, gain_scenario, main, scenario_label)
from diagrams.scenario import SCENARIO_DIR, load_scenario

DURATION_S = 0.5


def _run_gains(out, *extra):
    result = subprocess.run(
        [sys.executable, "-m", "diagrams.gains_cli", "--duration", str(DURATION_S), "--out", str(out),
         "--jobs", "2", "--transient-steps", "0", *extra],
        capture_output=True, text=True, timeout=600)
    assert result.returncode == 0, result.stderr
    return out, json.loads((out / "gains.json").read_text()), result.stdout


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    # No --base, no --scenarios: the default scenario at the paper's three gains.
    return _run_gains(tmp_path_factory.mktemp("gains") / "out")


@pytest.fixture(scope="module")
def explicit(tmp_path_factory):
    # Scenarios as they are; one given as a file path: its files are named after its stem.
    return _run_gains(tmp_path_factory.mktemp("gains_explicit") / "out",
                      "--scenarios", f"high_gain,{SCENARIO_DIR / 'low_gain.yaml'}")


def test_the_paper_gains_are_the_gain_scenarios_kz():
    # The labels and Kz of --base are those of the paper's three gain scenarios.
    assert tuple(PAPER_GAINS) == GAIN_SCENARIOS
    assert PAPER_GAINS == {name: load_scenario(name).controller.kp[2] for name in GAIN_SCENARIOS}
    assert PAPER_GAINS == {"high_gain": 1100.0, "middle_gain": 950.0, "low_gain": 900.0}


def test_a_base_run_changes_only_kz_and_switches_the_monitor_on():
    base = load_scenario("bent_knee_damped")
    assert not base.drm_monitor.enabled
    scenario = gain_scenario("bent_knee_damped", 950.0)
    assert scenario.controller.kp == [base.controller.kp[0], base.controller.kp[1], 950.0]
    assert scenario.drm_monitor.enabled
    changed = dataclasses.replace(scenario, controller=base.controller, drm_monitor=base.drm_monitor)
    assert changed == base
    assert dataclasses.replace(scenario.controller, kp=base.controller.kp) == base.controller
    # Without a Kz the scenario's own gains.
    assert gain_scenario("low_gain").controller.kp == load_scenario("low_gain").controller.kp
    # The old walker at the paper's gains is its three gain scenarios (but their names).
    for label in GAIN_SCENARIOS:
        old = gain_scenario("compensated", PAPER_GAINS[label])
        assert dataclasses.replace(old, name=label, description="") == dataclasses.replace(
            gain_scenario(label), description="")


def test_the_workers_get_small_values_not_scenarios():
    runs = gain_runs(_parser().parse_args(["--duration", "1", "--out", "x", "--base", "compensated"]))
    assert runs == [{"label": label, "scenario": "compensated", "kz": kz} for label, kz in PAPER_GAINS.items()]
    assert len(pickle.dumps(runs)) < 300
    default = gain_runs(_parser().parse_args(["--duration", "1", "--out", "x"]))
    assert [run["scenario"] for run in default] == ["default"] * 3
    explicit = gain_runs(_parser().parse_args(["--duration", "1", "--out", "x", "--scenarios", "low_gain,a/b.yaml"]))
    assert explicit == [{"label": "low_gain", "scenario": "low_gain", "kz": None},
                        {"label": "b", "scenario": "a/b.yaml", "kz": None}]


@pytest.mark.slow
def test_json_has_every_gain_and_field(study):
    out, summary, stdout = study
    assert summary["base"] == "default"
    assert list(summary["gains"]) == list(GAIN_SCENARIOS)
    default_kp = load_scenario("default").controller.kp
    for name, entry in summary["gains"].items():
        # The default's gains with the paper's Kz of this label.
        assert entry["scenario"] == "default"
        assert entry["kp"] == [default_kp[0], default_kp[1], PAPER_GAINS[name]]
        for key in ("fell", "steps", "mean_step_length_m", "mean_speed_kmh", "drmsi", "rmsi",
                    "drmsi_mean_step_range", "rmsi_mean_step_range", "mean_waist_height_m"):
            assert key in entry, (name, key)
        assert entry["duration_s"] == pytest.approx(DURATION_S, abs=1e-9) or entry["fell"]
        assert set(entry["drmsi"]) == {"mean", "min", "max"}
        assert entry["drmsi"]["min"] <= entry["drmsi"]["mean"] <= entry["drmsi"]["max"]
        assert 0.5 < entry["mean_waist_height_m"] < 1.0  # a 1.7 m humanoid's pelvis, standing
        assert name in stdout
    assert [summary["gains"][n]["kp"][2] for n in GAIN_SCENARIOS] == [1100.0, 950.0, 900.0]
    # The override reaches the walk: from the same start, the three gains' waists part.
    waists = [np.load(out / f"drm_{name}.npz")["waist_z"] for name in GAIN_SCENARIOS]
    assert waists[0][0] == waists[1][0] == waists[2][0]
    assert not np.array_equal(waists[0], waists[1]) and not np.array_equal(waists[1], waists[2])


@pytest.mark.slow
def test_explicit_scenarios_run_as_they_are(explicit):
    out, summary, stdout = explicit
    assert summary["base"] is None
    assert list(summary["gains"]) == ["high_gain", "low_gain"]
    assert summary["gains"]["high_gain"]["scenario"] == "high_gain"
    assert summary["gains"]["low_gain"]["scenario"] == str(SCENARIO_DIR / "low_gain.yaml")
    for name, entry in summary["gains"].items():
        assert entry["kp"] == load_scenario(name).controller.kp
    assert {summary["figures"][k] for k in ("fig13a", "fig13b")} == {
        "fig13a_high_gain.png", "fig13b_low_gain.png"}
    assert (out / "drm_low_gain.npz").exists()


@pytest.mark.slow
@pytest.mark.parametrize("which", ["study", "explicit"])
def test_statistics_match_the_logged_drm_vectors(which, request):
    out, summary, _ = request.getfixturevalue(which)
    for name, entry in summary["gains"].items():
        log = np.load(out / f"drm_{name}.npz")
        names = list(log["drm_vector_names"])
        t = log["t"]
        assert t[-1] == pytest.approx(entry["duration_s"], abs=3.1e-3)
        assert np.all(np.diff(t) == pytest.approx(3e-3))  # one sample per 3 ms
        drmsi = log["drm_vector"][:, names.index("drmsi")]
        rmsi = log["drm_vector"][:, names.index("rmsi")]
        assert entry["drmsi"]["mean"] == pytest.approx(drmsi.mean(), rel=1e-12)
        assert entry["drmsi"]["max"] == pytest.approx(drmsi.max(), rel=1e-12)
        assert entry["rmsi"]["min"] == pytest.approx(rmsi.min(), rel=1e-12)
        assert entry["mean_waist_height_m"] == pytest.approx(log["waist_z"].mean(), rel=1e-12)
        # Per-step ranges, recomputed from the exchange count of the gait vector.
        exchanges = np.round(log["gait_vector"][:, 3]).astype(int)
        starts = np.flatnonzero(np.diff(exchanges) > 0) + 1
        ranges = [np.ptp(drmsi[a:b]) for a, b in zip(starts[:-1], starts[1:])]
        if ranges:
            assert entry["drmsi_mean_step_range"] == pytest.approx(np.mean(ranges), rel=1e-12)
        else:
            assert entry["drmsi_mean_step_range"] is None
        # The shape index is a sum of non-negative volumes.
        assert np.all(drmsi >= 0) and np.all(rmsi >= 0)
        # Along the walk too: flat support foot -> fixed ankle, knee segment;
        # toe pivot -> ankle segment, knee ellipse.
        v = log["drm_vector"]
        toe = v[:, names.index("toe_pivot")] > 0.5
        knee = v[:, names.index("drm_rank.support_knee")]
        ankle = v[:, names.index("drm_rank.support_ankle")]
        assert np.all(knee[~toe] == 1) and np.all(ankle[~toe] == 0)
        assert np.all(knee[toe] == 2) and np.all(ankle[toe] == 1)


def test_scenario_files_are_named_after_their_stem():
    assert scenario_label("high_gain") == "high_gain"
    assert scenario_label("path/to/file.yaml") == "file"
    assert scenario_label("/abs/my gain.yml") == "my_gain"


@pytest.mark.slow
def test_figures_are_written(study):
    out, summary, _ = study
    expected = set(FIGURE_FILES.values()) | {f"fig13{l}_{n}.png" for l, n in zip("abc", GAIN_SCENARIOS)}
    assert set(summary["figures"].values()) == expected
    for name in expected:
        data = (out / name).read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 10_000, name


@pytest.mark.parametrize("argv, fragment", [
    (["--duration", "0"], "--duration"),
    (["--duration", "nan"], "--duration"),
    (["--duration", "1", "--jobs", "0"], "--jobs"),
    (["--duration", "1", "--scenarios", "high_gain,nope"], "nope"),
    (["--duration", "1", "--base", "nope"], "unknown scenario 'nope'"),
    (["--duration", "1", "--base", " "], "--base"),
    (["--duration", "1", "--base", "default", "--scenarios", "high_gain"], "not allowed with"),
    (["--duration", "1", "--scenarios", "high_gain", "--base", "default"], "not allowed with"),
    (["--duration", "1", "--transient-steps", "-1"], "--transient-steps"),
    (["--duration", "abc"], "--duration"),
    (["--duration", "1", "--jobs", "2", "--scheduler", "tcp://127.0.0.1:1"], "not allowed with"),
])
def test_bad_input_one_line_exit_2_nothing_written(tmp_path, capsys, argv, fragment):
    out = tmp_path / "out"
    try:
        code = main(argv + ["--out", str(out)])
    except SystemExit as e:  # argparse type errors
        code = e.code
    assert code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: ") and fragment in err[0]
    assert list(tmp_path.iterdir()) == []


def test_existing_output_refused_without_force(tmp_path, capsys):
    out = tmp_path / "out"
    out.mkdir()
    (out / "keep.txt").write_text("old")
    assert main(["--duration", "1", "--out", str(out)]) == 2
    assert "--force" in capsys.readouterr().err
    assert (out / "keep.txt").read_text() == "old"
