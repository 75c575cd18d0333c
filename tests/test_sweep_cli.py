"""``vls-sweep`` end to end: a 2 x 2 grid on a 2-worker LocalCluster, error rows,
--resume after an interrupt and a kill, an external scheduler with two worker
processes, and the refusals.

Runs are 1 s (the walks only begin): the outcome values are compared with
the same walks simulated here in the test process (the override applied by
hand), not with stored numbers.
"""

import json
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import psutil
import pytest

# Each run walks through diagrams/simulate.py (simulate_walk), which lands with
# the redesign-core work; until it is on main these tests cannot run.
pytest.importorskip("diagrams.simulate", reason="diagrams/simulate.py (simulate_walk) not on this branch yet")

from diagrams.scenario import load_scenario  # noqa: E402
from diagrams.sweep import DRM_COLUMNS, OUTCOME_COLUMNS, row_from_walk, walk_arrays_with_drm
from diagrams.sweep_cli import JOURNAL_FILE, RUNS_FILE, SWEEP_FILE, main, read_rows

REPO = Path(__file__).resolve().parents[1]
GRID_ARGS = ["--base", "default", "--grid", "controller.kp[2]=900,1100",
             "--grid", "ground_friction=0.6,0.8", "--set", "drm_monitor.enabled=false",
             "--duration", "1", "--quiet"]
GRID_VALUES = [(900.0, 0.6), (900.0, 0.8), (1100.0, 0.6), (1100.0, 0.8)]
# Columns that differ between two runs of the same walk.
TIMING_COLUMNS = ("wall_s",)


def _same(a, b) -> bool:
    if a is None or (isinstance(a, float) and np.isnan(a)):
        return b is None or (isinstance(b, float) and np.isnan(b)) or b is pd.NA
    return a == b


@pytest.fixture(scope="module")
def grid_sweep(tmp_path_factory):
    out = tmp_path_factory.mktemp("sweep") / "grid"
    assert main([*GRID_ARGS, "--out", str(out), "--workers", "2"]) == 0
    return out, pd.read_parquet(out / RUNS_FILE), json.loads((out / SWEEP_FILE).read_text())


def test_grid_rows_and_columns(grid_sweep):
    out, table, sweep = grid_sweep
    expected_columns = ["run_id", "overrides", "controller.kp[2]", "ground_friction",
                        *OUTCOME_COLUMNS]
    assert list(table.columns) == expected_columns  # the monitor is off: no DRM columns
    assert not set(DRM_COLUMNS) & set(table.columns)
    assert list(table["run_id"]) == [0, 1, 2, 3]
    # Full grid, the first key varying slowest; overrides hold the --set too.
    assert list(zip(table["controller.kp[2]"], table["ground_friction"])) == GRID_VALUES
    for (kz, mu), text in zip(GRID_VALUES, table["overrides"]):
        assert json.loads(text) == {"drm_monitor.enabled": False, "controller.kp[2]": kz,
                                    "ground_friction": mu}
    assert (table["error"] == "").all()
    assert (table["wall_s"] > 0).all()
    assert (table["survival_s"] == 1.0).all() and not table["fell"].any()
    assert sweep["status"] == "complete" and sweep["runs"] == 4 and sweep["failed"] == 0
    assert sweep["engine"]["kind"] == "LocalCluster" and sweep["engine"]["workers"] == 2
    assert sweep["spec"]["grid"] == [["controller.kp[2]", [900.0, 1100.0]],
                                     ["ground_friction", [0.6, 0.8]]]
    assert len(read_rows(out)) == 4  # the journal holds the same rows
    for name in ("map_survival.png", "map_steps.png", "map_step_length.png", "map_speed.png"):
        assert (out / name).read_bytes()[:4] == b"\x89PNG", name
    assert "| 900 | 1 | 1 |" in (out / "table.md").read_text()


def test_grid_values_equal_the_same_walk_simulated_here(grid_sweep):
    from diagrams.simulate import simulate_walk

    _, table, _ = grid_sweep
    scenario = load_scenario("default")
    scenario.drm_monitor.enabled = False
    scenario.controller.kp[2] = 900.0
    scenario.ground_friction = 0.8
    result = simulate_walk(scenario, 1.0)
    here = row_from_walk(walk_arrays_with_drm(result), result.summary, drm=False)
    there = table.iloc[1].to_dict()
    assert here["mean_waist_height_m"] is not None
    for column in OUTCOME_COLUMNS:
        if column in TIMING_COLUMNS:
            continue
        assert _same(here[column], there[column]), column
    # The four walks differ (the keys reach the workers' diagrams).
    assert table["mean_waist_height_m"].nunique() == 4


def test_a_run_that_raises_is_an_error_row(tmp_path):
    # A value that passes the scenario's validation but fails when the run's
    # diagram is built (a push on a body the humanoid does not have: only the
    # built plant knows its bodies) becomes an error row, not the end of the sweep.
    base = tmp_path / "pushed.yaml"
    base.write_text("base: default\n"
                    "pushes:\n"
                    "  - {body: waist, force_n: [0.0, 0.0, 0.0], duration_s: 0.05}\n")
    out = tmp_path / "out"
    code = main(["--base", str(base), "--grid", "pushes[0].body=waist,not_a_link",
                 "--set", "drm_monitor.enabled=false", "--duration", "0.2", "--quiet",
                 "--workers", "1", "--out", str(out)])
    assert code == 0
    table = pd.read_parquet(out / RUNS_FILE)
    assert list(table["error"] == "") == [True, False]
    assert "not_a_link" in table["error"][1] and "Error" in table["error"][1].split(":")[0]
    assert table["fell"].isna()[1] and table["steps"].isna()[1] and not table["fell"].isna()[0]
    sweep = json.loads((out / SWEEP_FILE).read_text())
    assert sweep["status"] == "complete" and sweep["failed"] == 1
    assert sweep["failures"][0]["run_id"] == 1 and "not_a_link" in sweep["failures"][0]["error"]
    assert "error" in (out / "table.md").read_text()


def _journal_rows(out: Path) -> list[dict]:
    path = out / JOURNAL_FILE
    if not path.exists():
        return []
    return [json.loads(line) for line in path.read_text().splitlines() if line.strip()]


def _start_sweep(args, out):
    return subprocess.Popen(
        [sys.executable, "-m", "diagrams.sweep_cli", *args, "--out", str(out)],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True,
        cwd=REPO)


def _wait_for_rows(process, out, at_least, timeout_s=300):
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if len(_journal_rows(out)) >= at_least:
            return
        assert process.poll() is None, process.communicate()
        time.sleep(0.2)
    raise AssertionError("the sweep made no progress")


def _gone(processes, timeout_s=30) -> bool:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        alive = [p for p in processes if p.is_running() and p.status() != psutil.STATUS_ZOMBIE]
        if not alive:
            return True
        time.sleep(0.2)
    return False


@pytest.mark.slow
def test_interrupt_and_kill_then_resume_repeat_no_finished_run(tmp_path):
    run_count = 12
    out = tmp_path / "out"
    kz = [800.0 + 50.0 * i for i in range(run_count)]
    args = ["--base", "default", "--grid", "controller.kp[2]=" + ",".join(f"{k:g}" for k in kz),
            "--set", "drm_monitor.enabled=false", "--duration", "1.0", "--workers", "1"]
    # 1. Ctrl-C (SIGINT to the process group, as a terminal sends it) after the first run. The
    # runs are 1 s walks, 12 of them, so that the eleven left take tens of seconds, not the few
    # seconds in which a loaded machine may leave this process unscheduled (with six 0.4 s walks,
    # then six 1 s walks, the sweep finished all of them before the signal under load).
    first = _start_sweep(args, out)
    _wait_for_rows(first, out, 1)
    children = psutil.Process(first.pid).children(recursive=True)
    assert children  # the worker process (and its helpers)
    os.killpg(first.pid, signal.SIGINT)
    _, stderr = first.communicate(timeout=120)
    assert first.returncode == 130, stderr
    assert "interrupted" in stderr and "--resume" in stderr
    assert _gone(children), "worker processes left behind"
    kept = {r["run_id"]: r for r in _journal_rows(out)}
    assert 1 <= len(kept) < run_count
    sweep = json.loads((out / SWEEP_FILE).read_text())
    assert sweep["status"] == "interrupted" and sweep["finished"] == len(kept)
    assert len(pd.read_parquet(out / RUNS_FILE)) == len(kept)  # the table was written

    # 2. --resume (no spec arguments: read from sweep.json), killed hard after one more run.
    second = _start_sweep(["--resume", "--quiet"], out)
    _wait_for_rows(second, out, len(kept) + 1)
    children = psutil.Process(second.pid).children(recursive=True)
    second.kill()
    second.communicate(timeout=60)
    assert _gone(children), "worker processes outlived a killed sweep"
    rows = _journal_rows(out)
    assert len(rows) == len({r["run_id"] for r in rows}) < run_count or len(rows) == run_count

    # 3. --resume with the same arguments: the rest, and no finished run again.
    before = {r["run_id"]: r for r in _journal_rows(out)}
    third = _start_sweep([*args, "--resume", "--quiet"], out)
    stdout, stderr = third.communicate(timeout=600)
    assert third.returncode == 0, stderr
    rows = _journal_rows(out)
    ids = [r["run_id"] for r in rows]
    assert sorted(ids) == list(range(run_count)), "a run was repeated or lost"
    for run_id, row in before.items():  # the earlier rows are the ones kept, untouched
        assert next(r for r in rows if r["run_id"] == run_id) == row
    table = pd.read_parquet(out / RUNS_FILE)
    assert list(table["run_id"]) == list(range(run_count))
    assert list(table["controller.kp[2]"]) == kz
    sweep = json.loads((out / SWEEP_FILE).read_text())
    assert sweep["status"] == "complete" and sweep["finished"] == run_count
    assert sweep["sessions"][-1]["ran"] == run_count - len(before)
    assert len(sweep["sessions"]) == 3  # the killed session recorded itself when it started


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.mark.slow
def test_external_scheduler_and_two_worker_processes_give_the_same_rows(grid_sweep, tmp_path):
    _, local, _ = grid_sweep
    port = _free_port()
    address = f"tcp://127.0.0.1:{port}"
    dask = [sys.executable, "-m", "dask"]
    processes = [subprocess.Popen(
        [*dask, "scheduler", "--host", "127.0.0.1", "--port", str(port), "--no-dashboard"],
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)]
    try:
        for _ in range(2):
            processes.append(subprocess.Popen(
                [*dask, "worker", address, "--nthreads", "1", "--nworkers", "1",
                 "--no-dashboard", "--host", "127.0.0.1"],
                stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True,
                cwd=tmp_path))
        from distributed import Client

        with Client(address, timeout="120s") as client:
            client.wait_for_workers(2, timeout=240)
        out = tmp_path / "external"
        assert main([*GRID_ARGS, "--out", str(out), "--scheduler", address]) == 0
        external = pd.read_parquet(out / RUNS_FILE)
        sweep = json.loads((out / SWEEP_FILE).read_text())
        assert sweep["engine"]["kind"] == "external scheduler" and sweep["engine"]["workers"] == 2
        assert list(external.columns) == list(local.columns)
        pd.testing.assert_frame_equal(external.drop(columns=list(TIMING_COLUMNS)),
                                      local.drop(columns=list(TIMING_COLUMNS)))
        # The cluster is the user's: it still runs after the sweep.
        assert all(p.poll() is None for p in processes)
    finally:
        for p in reversed(processes):
            os.killpg(p.pid, signal.SIGTERM)
        for p in processes:
            try:
                p.wait(timeout=30)
            except subprocess.TimeoutExpired:
                os.killpg(p.pid, signal.SIGKILL)
                p.wait()


@pytest.mark.parametrize("extra, fragment", [
    (["--grid", "controller.kpp[2]=1,2"], "unknown key 'kpp'"),
    (["--grid", "controller.kp[3]=1,2"], "index 3 out of range"),
    (["--grid", "controller=1,2"], "is a group"),
    (["--grid", "controller.kp=1,2"], "is a list"),
    (["--grid", "controller.kp[2]=900,abc"], "'abc' is not a finite number"),
    (["--grid", "controller.kp[2]=900,-5"], "'controller.kp[2]': must be >= 0"),
    (["--grid", "controller.kp[2]=900,900"], "repeated"),
    (["--grid", "controller.kp[2]"], "expected KEY=VALUE"),
    (["--grid", "controller.kp[2]=900,"], "no empty value"),
    (["--set", "controller.sole_clip.enabled=maybe", "--grid", "ground_friction=0.5,0.6"],
     "'maybe' is not true or false"),
    (["--grid", "controller.knee_pd_kp=100,200"], "moved to 'joint_pd.gains.knees.kp'"),
    (["--grid", "joint_pd.gains.elbows.kp=100,200"], "has no entry 'elbows'"),
    (["--grid", "joint_pd.gains.knees.kp=100,-1"], "'joint_pd.gains.knees.kp': must be >= 0"),
    (["--grid", "ground_friction=0.5,1.5"], "ground_friction"),
    (["--random", "ground_friction=0.9:0.5", "--samples", "3"], "LO must be below HI"),
    (["--random", "ground_friction=0.5:0.9"], "--samples"),
    (["--random", "ground_friction=0.5:0.9", "--samples", "0"], "--samples must be >= 1"),
    (["--random", "controller.mode=a:b", "--samples", "2"], "only numbers"),
    (["--grid", "ground_friction=0.5,0.6", "--samples", "2"], "--samples needs"),
    (["--grid", "ground_friction=0.5,0.6", "--set", "ground_friction=0.7"], "given twice"),
    ([], "nothing to sweep"),
    (["--study", "nope"], "unknown study"),
    (["--grid", "ground_friction=0.5,0.6", "--workers", "0"], "--workers must be >= 1"),
    (["--grid", "ground_friction=0.5,0.6", "--duration", "-1"], "--duration"),
    (["--grid", "ground_friction=0.5,0.6", "--duration", "nan"], "--duration"),
    (["--grid", "ground_friction=0.5,0.6", "--base", "no_such_scenario"], "unknown scenario"),
    (["--grid", "ground_friction=0.5,0.6", "--resume"], "holds no sweep"),
    (["--alone", "controller.kp[2]=+-10%", "--grid", "ground_friction=0.5,0.6"],
     "cannot be combined"),
    (["--alone", "controller.kp[2]=+-10%", "--study", "gains"], "cannot be combined"),
    (["--alone", "controller.mode=+-10%"], "give its values, not a percentage"),
    (["--alone", "controller.desired_head_pitch_rad=+-10%"], "a percentage of it is no change"),
    (["--alone", "controller.kp[2]=+-100%"], "must be in (0, 100)"),
    (["--alone", "controller.kp[2]=1000,1100"], "1100.0 is the base value"),
    (["--alone", "controller.kp[2]=1000,1000"], "repeated"),
    (["--alone", "controller.kp[2]=1000,"], "no empty value"),
    (["--alone", "controller.kp[2]=+-10%", "--set", "controller.kp[2]=900"], "given twice"),
    (["--alone", "controller.kpp[2]=+-10%"], "unknown key 'kpp'"),
])
def test_bad_input_one_error_line_exit_2_nothing_written(tmp_path, capsys, extra, fragment):
    out = tmp_path / "out"
    argv = ["--base", "default", "--duration", "1", *extra, "--out", str(out)]
    try:
        code = main(argv)
    except SystemExit as e:
        code = e.code
    assert code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: ") and fragment in err[0], err
    assert list(tmp_path.iterdir()) == []


def test_an_existing_folder_is_refused_and_a_foreign_one_never_replaced(tmp_path, capsys):
    args = ["--base", "default", "--grid", "ground_friction=0.5,0.6", "--duration", "1"]
    out = tmp_path / "out"
    out.mkdir()
    (out / "keep.txt").write_text("mine")
    assert main([*args, "--out", str(out)]) == 2
    assert "--force" in capsys.readouterr().err
    assert main([*args, "--out", str(out), "--force"]) == 2
    assert "not written by vls-drm" in capsys.readouterr().err
    assert (out / "keep.txt").read_text() == "mine"


def test_resume_refuses_another_spec(grid_sweep, capsys):
    out, _, _ = grid_sweep
    changed = [a if a != "ground_friction=0.6,0.8" else "ground_friction=0.6,0.9" for a in GRID_ARGS]
    assert main([*changed, "--out", str(out), "--resume"]) == 2
    assert "differs" in capsys.readouterr().err
    # The same spec again: nothing left to run, nothing repeated.
    rows_before = read_rows(out)
    assert main([*GRID_ARGS, "--out", str(out), "--resume"]) == 0
    assert read_rows(out) == rows_before
    assert len((out / JOURNAL_FILE).read_text().splitlines()) == 4


def test_step_length_alternation_measures_a_limp_after_the_transient():
    from diagrams.sweep import TRANSIENT_STEPS, step_length_alternation

    transient = [0.1, 0.9, 0.2, 0.8, 0.3][:TRANSIENT_STEPS]
    # Alike steps: 0; a long-short limp 0.6 / 0.2: 0.4; the transient left out.
    assert step_length_alternation(transient + [0.4] * 8) == pytest.approx(0.0)
    assert step_length_alternation(transient + [0.6, 0.2] * 4) == pytest.approx(0.4)
    # A short walk keeps all its steps; one step has no alternation.
    assert step_length_alternation([0.3, 0.5, 0.3]) == pytest.approx(0.2)
    assert step_length_alternation([0.4]) is None


@pytest.mark.filterwarnings("ignore::pytest.PytestUnraisableExceptionWarning")  # the lost exception
def test_an_interrupt_lost_in_a_gc_callback_still_ends_the_sweep():
    """A Ctrl-C whose exception Python swallows (raised inside a gc callback) is still seen.

    The signal is raised from a garbage-collector callback, where Python prints "Exception
    ignored" and drops the handler's exception (as it did in CI inside Dask's GCDiagnosis
    callback); vls-sweep's StopRequests(interrupt_at_once=True) remembers it, and the sweep's
    check after the next finished run raises.
    """
    import gc

    from diagrams.cli import StopRequests

    fired = []

    def callback(phase, info):
        if phase == "start" and not fired:
            fired.append(True)
            signal.raise_signal(signal.SIGINT)

    with StopRequests(interrupt_at_once=True) as stop:
        gc.callbacks.append(callback)
        try:
            gc.collect()  # the handler's KeyboardInterrupt is lost inside the callback ...
        finally:
            gc.callbacks.remove(callback)
        assert fired and stop() and stop.signal_name == "SIGINT"
        with pytest.raises(KeyboardInterrupt):
            stop.raise_if_requested()  # ... and raised by the check
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler
    with StopRequests(interrupt_at_once=True) as stop:
        stop.raise_if_requested()  # nothing received: nothing raised
        with pytest.raises(KeyboardInterrupt):
            signal.raise_signal(signal.SIGTERM)  # the first signal raises at once
        assert stop.signal_name == "SIGTERM"


# ------------------------------------------------------------ --alone: one key at a time
ALONE_ARGS = ["--base", "default", "--alone", "controller.kp[2]=+-10%",
              "--alone", "controller.desired_head_height_m=1.7", "--set", "drm_monitor.enabled=false",
              "--duration", "0.6", "--quiet"]


def test_alone_runs_the_centre_then_each_value_with_only_its_key_changed(tmp_path):
    from diagrams.simulate import simulate_walk

    out = tmp_path / "alone"
    assert main([*ALONE_ARGS, "--out", str(out), "--workers", "1"]) == 0
    table = pd.read_parquet(out / RUNS_FILE)
    sweep = json.loads((out / SWEEP_FILE).read_text())
    assert list(table.columns) == ["run_id", "overrides", "controller.kp[2]",
                                   "controller.desired_head_height_m",
                                   *OUTCOME_COLUMNS]
    # Run 0 is the base (with the --set); then each value alone, the other key at the base's.
    assert list(zip(table["controller.kp[2]"], table["controller.desired_head_height_m"])) == [
        (1100.0, 1.75), (990.0, 1.75), (1210.0, 1.75), (1100.0, 1.7)]
    assert [json.loads(o) for o in table["overrides"]] == [
        {"drm_monitor.enabled": False},
        {"drm_monitor.enabled": False, "controller.kp[2]": 990.0},
        {"drm_monitor.enabled": False, "controller.kp[2]": 1210.0},
        {"drm_monitor.enabled": False, "controller.desired_head_height_m": 1.7}]
    assert sweep["spec"]["alone"] == [["controller.kp[2]", [990.0, 1210.0]],
                                      ["controller.desired_head_height_m", [1.7]]]
    # The centre is the base scenario's own walk, the same numbers as simulated here.
    scenario = load_scenario("default")
    scenario.drm_monitor.enabled = False
    here = row_from_walk(walk_arrays_with_drm(result := simulate_walk(scenario, 0.6)),
                         result.summary, drm=False)
    for column in OUTCOME_COLUMNS:
        if column not in TIMING_COLUMNS:
            assert _same(here[column], table.iloc[0][column]), column
    # Each changed value reaches its worker's diagram: four different walks (a key of the
    # law, which acts from t = 0; friction 0.6 instead of 0.7 moves this 0.6 s walk by
    # 1e-12 only, no foot slipping, and its mean waist was the base's on Drake 1.58).
    assert table["mean_waist_height_m"].nunique() == 4
    assert not table["fell"].any()
    text = (out / "table.md").read_text()
    assert "| `controller.kp[2]` | 1100 | - | 990 (-10 %) | 1210 (+10 %) | - |" in text
    assert "| `controller.desired_head_height_m` | 1.75 | - | 1.7 (-3 %) | 1.75 | - |" in text
    assert (out / "outcomes_alone.png").read_bytes()[:4] == b"\x89PNG"
    # --resume with no spec arguments reads the spec (its alone keys too): nothing to run.
    assert main(["--out", str(out), "--resume", "--quiet"]) == 0
    assert len(read_rows(out)) == 4
