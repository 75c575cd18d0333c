"""The bad-input catalogue: every bad input is one `error:` line, exit 2, and nothing written.

Each row is (program, argv, a fragment the one line must contain). The
programs run in-process from a scratch folder holding a few prepared inputs
(a file, a folder without the marker, scenario files); after each row the
scratch folder must be exactly as it was: no output, no temporary folder.
The checks all come before any simulation, so the whole table takes seconds.
"""

import json

import pytest

from diagrams import avoid_cli, diagram_cli, fourlink_cli, gains_cli, model_cli, walk_cli
from diagrams.output import MARKER_NAME

PROGRAMS = {
    "vls-walk": walk_cli.main,
    "vls-model": model_cli.main,
    "vls-fourlink": fourlink_cli.main,
    "vls-diagram": diagram_cli.main,
    "vls-gains": gains_cli.main,
    "vls-avoid": avoid_cli.main,
}

# Files in the scratch folder (the current folder of every row).
SCENARIOS = {
    "empty.yaml": "",
    "knee_kp.yaml": "joint_pd:\n  gains:\n    knees: {kp: -1.0, kd: 5.0}\n",
    "knee_kd.yaml": "joint_pd:\n  gains:\n    left_knee: {kp: 150.0, kd: -5.0}\n",
    "trunk_kp.yaml": "base: high_gain\njoint_pd:\n  gains:\n    hips: {kp: -1.0}\n",
    "trunk_off.yaml": "base: high_gain\njoint_pd:\n  gains:\n    hips: {kp: 0.0, kd: 0.0}\n",
    "twice.yaml": "joint_pd:\n  gains:\n    knees: {kp: 1.0}\n    right_knee: {kp: 2.0}\n",
    "part_value.yaml": "controller:\n  sole_clip: {load: guess}\n",
    # The old flat controller keys (before the split into parts and the driver).
    "old_switch.yaml": "controller:\n  gravity_compensation: true\n",
    "old_gain.yaml": "base: high_gain\ncontroller:\n  knee_pd_kp: 200.0\n",
    "old_posture.yaml": "controller:\n  posture_pd_joints: [left_elbow]\n",
    "infinite.yaml": "ground_friction: .inf\n",
    "nan_target.yaml": "target:\n  position_m: [6.0, .nan, 1.55]\n",
    "joint.yaml": "joint_pd:\n  gains:\n    left_elbow: {kp: 1.0}\n    no_such_joint: {kp: 1.0}\n",
    "meshcat.yaml": "logging:\n  meshcat_period_s: 1.0e-6\n",
    "log_memory.yaml": "logging:\n  log_period_s: 1.0e-6\n",
    "params.yaml": "humanoid_params_file: no_such_table.yaml\n",
    "big_step.yaml": "plant:\n  time_step: 0.01\n",
    "inf_plant.yaml": "plant:\n  penetration_allowance: .inf\n",
    "typo.yaml": "controler:\n  kp: [1, 2, 3]\n",
    "bad_type.yaml": "controller:\n  kp: [1, two, 3]\n",
    "a/high_gain.yaml": "name: a\n",
    "b/high_gain.yaml": "name: b\n",
}

CATALOGUE = [
    # ---- output folders (every program): never ., a parent of it, a file, an unmarked folder
    ("vls-walk", ["--out", ".", "--force"], "current folder"),
    ("vls-walk", ["--out", "./", "--force"], "current folder"),
    ("vls-walk", ["--out", "..", "--force"], "parent of the current folder"),
    ("vls-walk", ["--out", "afile", "--force"], "is not a folder"),
    ("vls-walk", ["--out", "afile/run"], "'afile' is not a folder"),
    ("vls-walk", ["--out", "theirs", "--force"], "no .vls-drm-output marker"),
    ("vls-walk", ["--out", "ours"], "--force"),
    ("vls-walk", ["--out", ""], "empty"),
    ("vls-model", ["--out", ".", "--force"], "current folder"),
    ("vls-model", ["--out", "afile", "--force"], "is not a folder"),
    ("vls-model", ["--out", "afile/run"], "is not a folder"),
    ("vls-model", ["--out", "theirs", "--force"], "marker"),
    ("vls-fourlink", ["--out", ".", "--force"], "current folder"),
    ("vls-fourlink", ["--out", "afile", "--force"], "is not a folder"),
    ("vls-fourlink", ["--out", "theirs", "--force"], "marker"),
    ("vls-diagram", ["--out", "..", "--force"], "parent of the current folder"),
    ("vls-diagram", ["--out", "afile/run"], "is not a folder"),
    ("vls-diagram", ["--out", "theirs", "--force"], "marker"),
    ("vls-gains", ["--duration", "1", "--out", ".", "--force"], "current folder"),
    ("vls-gains", ["--duration", "1", "--out", "afile/run"], "is not a folder"),
    ("vls-gains", ["--duration", "1", "--out", "theirs", "--force"], "marker"),
    # ---- vls-walk's own options
    ("vls-walk", ["--out", "run", "--time-step", "1"], "controller.control_period_s"),
    ("vls-walk", ["--out", "run", "--time-step", "inf"], "finite"),
    ("vls-walk", ["--out", "run", "--time-step", "nan"], "finite"),
    ("vls-walk", ["--out", "run", "--time-step", "0"], "plant.time_step"),
    ("vls-walk", ["--out", "run", "--time-step", "-0.001"], "plant.time_step"),
    ("vls-walk", ["--out", "run", "--time-step", "1e-9"], ">= 1e-05"),
    ("vls-walk", ["--out", "run", "--time-step", "abc"], "--time-step"),
    ("vls-walk", ["--out", "run", "--duration", "0"], "--duration"),
    ("vls-walk", ["--out", "run", "--duration", "-1"], "--duration"),
    ("vls-walk", ["--out", "run", "--duration", "nan"], "--duration"),
    ("vls-walk", ["--out", "run", "--duration", "inf"], "--duration"),
    ("vls-walk", ["--out", "run", "--duration", "1e6"], "GiB"),
    ("vls-walk", ["--out", "run", "--seed", "-1"], "pose_sensor.seed"),
    ("vls-walk", ["--out", "run", "--seed", "1.5"], "--seed"),
    ("vls-walk", ["--out", "run", "--no-such-option"], "unrecognized"),
    ("vls-walk", ["--duration", "1"], "--out"),
    # ---- scenarios: where they are and what they hold, each naming the key
    ("vls-walk", ["--out", "run", "--scenario", "no_such_scenario"], "unknown scenario 'no_such_scenario'"),
    ("vls-walk", ["--out", "run", "--scenario", "missing.yaml"], "not found"),
    ("vls-walk", ["--out", "run", "--scenario", "afolder"], "is a folder"),
    ("vls-walk", ["--out", "run", "--scenario", "empty.yaml"], "empty"),
    ("vls-walk", ["--out", "run", "--scenario", "knee_kp.yaml"], "'joint_pd.gains.knees.kp'"),
    ("vls-walk", ["--out", "run", "--scenario", "knee_kd.yaml"], "'joint_pd.gains.left_knee.kd'"),
    ("vls-walk", ["--out", "run", "--scenario", "trunk_kp.yaml"], "'joint_pd.gains.hips.kp'"),
    ("vls-walk", ["--out", "run", "--scenario", "trunk_off.yaml"],
     "'controller.trunk_upright.enabled': needs joint-PD gains on left_hip and right_hip"),
    ("vls-walk", ["--out", "run", "--scenario", "twice.yaml"],
     "'joint_pd.gains.right_knee': joint 'right_knee' is already given by joint_pd.gains.knees"),
    ("vls-walk", ["--out", "run", "--scenario", "part_value.yaml"], "'controller.sole_clip.load'"),
    ("vls-walk", ["--out", "run", "--scenario", "old_switch.yaml"],
     "'controller.gravity_compensation': moved to 'controller.gravity_compensation.enabled'"),
    ("vls-walk", ["--out", "run", "--scenario", "old_gain.yaml"],
     "'controller.knee_pd_kp': moved to 'joint_pd.gains.knees.kp'"),
    ("vls-walk", ["--out", "run", "--scenario", "old_posture.yaml"],
     "'controller.posture_pd_joints': moved to 'joint_pd.gains"),
    ("vls-walk", ["--out", "run", "--scenario", "infinite.yaml"], "ground_friction"),
    ("vls-walk", ["--out", "run", "--scenario", "nan_target.yaml"], "target.position_m[1]"),
    ("vls-walk", ["--out", "run", "--scenario", "joint.yaml"], "'joint_pd.gains.no_such_joint'"),
    ("vls-walk", ["--out", "run", "--scenario", "meshcat.yaml"], "logging.meshcat_period_s"),
    ("vls-walk", ["--out", "run", "--scenario", "log_memory.yaml"], "logging.log_period_s"),
    ("vls-walk", ["--out", "run", "--scenario", "params.yaml"], "humanoid_params_file"),
    ("vls-walk", ["--out", "run", "--scenario", "big_step.yaml"], "plant.time_step"),
    ("vls-walk", ["--out", "run", "--scenario", "inf_plant.yaml"], "plant.penetration_allowance"),
    ("vls-walk", ["--out", "run", "--scenario", "typo.yaml"], "'controler': unknown key"),
    ("vls-walk", ["--out", "run", "--scenario", "bad_type.yaml"], "controller.kp[1]"),
    ("vls-diagram", ["--out", "run", "--scenario", "empty.yaml"], "empty"),
    ("vls-diagram", ["--out", "run", "--scenario", "afolder"], "is a folder"),
    ("vls-diagram", ["--out", "run", "--max-depth", "-1"], "--max-depth"),
    # ---- vls-gains: all checked before the first walk
    ("vls-gains", ["--duration", "1e6", "--out", "run"], "GiB"),
    ("vls-gains", ["--duration", "0", "--out", "run"], "--duration"),
    ("vls-gains", ["--duration", "1", "--scenarios", "knee_kp.yaml", "--out", "run"],
     "joint_pd.gains.knees.kp"),
    ("vls-gains", ["--duration", "1", "--scenarios", "old_gain.yaml", "--out", "run"],
     "moved to 'joint_pd.gains.knees.kp'"),
    ("vls-gains", ["--duration", "1", "--scenarios", "a/high_gain.yaml,b/high_gain.yaml", "--out", "run"],
     "the same files"),
    ("vls-gains", ["--duration", "1", "--scenarios", "high_gain,high_gain", "--out", "run"], "repeats"),
    ("vls-gains", ["--duration", "1", "--jobs", "0", "--out", "run"], "--jobs"),
    ("vls-gains", ["--duration", "1", "--base", "no_such_scenario", "--out", "run"],
     "unknown scenario 'no_such_scenario'"),
    ("vls-gains", ["--duration", "1", "--base", "knee_kp.yaml", "--out", "run"], "joint_pd.gains.knees.kp"),
    ("vls-gains", ["--duration", "1", "--base", "default", "--scenarios", "high_gain", "--out", "run"],
     "not allowed with argument --base"),
    # ---- vls-fourlink: bounds, memory
    ("vls-fourlink", ["--out", "run", "--resolution", "0.01"], "GiB"),
    ("vls-fourlink", ["--out", "run", "--resolution", "0"], "--resolution"),
    ("vls-fourlink", ["--out", "run", "--resolution", "nan"], "--resolution"),
    ("vls-fourlink", ["--out", "run", "--length", "-1"], "--length"),
    ("vls-fourlink", ["--out", "run", "--com-fraction", "2"], "--com-fraction"),
    ("vls-fourlink", ["--out", "run", "--scale", "inf"], "--scale"),
    # ---- vls-avoid: link, clearance, runs, scenario, output
    ("vls-avoid", ["--out", ".", "--force"], "current folder"),
    ("vls-avoid", ["--out", "afile/run"], "is not a folder"),
    ("vls-avoid", ["--out", "theirs", "--force"], "marker"),
    ("vls-avoid", ["--out", "run", "--link", "4"], "--link must be an intermediate link"),
    ("vls-avoid", ["--out", "run", "--clearance", "-0.01"], "--clearance"),
    ("vls-avoid", ["--out", "run", "--runs", "teleport"], "unknown run"),
    ("vls-avoid", ["--out", "run", "--scenario", "empty.yaml"], "empty"),
    ("vls-avoid", ["--out", "run", "--scenario", "afolder"], "is a folder"),
    ("vls-avoid", ["--out", "run", "--scenario", "typo.yaml"], "controler"),
    # ---- vls-model: its parameter table
    ("vls-model", ["--out", "run", "--params", "missing.yaml"], "missing.yaml"),
    ("vls-model", ["--out", "run", "--params", "afolder"], "is a folder"),
    ("vls-model", ["--out", "run", "--params", "empty.yaml"], "empty.yaml"),
]


@pytest.fixture
def scratch(tmp_path, monkeypatch):
    root = tmp_path / "scratch"
    root.mkdir()
    (root / "afile").write_text("a user's file\n")
    (root / "afolder").mkdir()
    (root / "theirs").mkdir()
    (root / "theirs" / "thesis.tex").write_text("a user's folder\n")
    (root / "ours").mkdir()
    (root / "ours" / MARKER_NAME).write_text(json.dumps({"vls_drm_output": 1}) + "\n")
    for name, text in SCENARIOS.items():
        (root / name).parent.mkdir(exist_ok=True)
        (root / name).write_text(text)
    monkeypatch.chdir(root)
    return root


def _tree(root):
    return {str(p.relative_to(root.parent)): (p.read_bytes() if p.is_file() else None)
            for p in sorted(root.parent.rglob("*"))}


@pytest.mark.parametrize("program, argv, fragment", CATALOGUE,
                         ids=[f"{p} {' '.join(a)}" for p, a, _ in CATALOGUE])
def test_bad_input_is_one_line_exit_2_and_nothing_written(scratch, capsys, program, argv, fragment):
    before = _tree(scratch)
    try:
        code = PROGRAMS[program](argv)
    except SystemExit as e:  # argparse's own errors
        code = e.code
    captured = capsys.readouterr()
    lines = captured.err.strip().splitlines()
    assert code == 2, captured.err
    assert len(lines) == 1 and lines[0].startswith("error: "), captured.err
    assert fragment in lines[0], lines[0]
    assert "Traceback" not in captured.err and captured.out == ""
    assert _tree(scratch) == before
