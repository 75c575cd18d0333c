"""vls-stability's event section at the command line, and its interrupts.

The event section's output (stability.json: section, columns, multipliers of
the map restricted to the section, the halving check) from a stand-in for the
walker's columns with known multipliers; Ctrl-C and SIGTERM: exit 130 with
one line, the finished tasks kept (in process, stand-in), or nothing written
when none had finished (a real run, signalled during its warm-up, in a
subprocess: its worker processes end with it).
"""

import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

N = 39


def _known_section_map():
    """A linear map on the section z_0 = 0 (gradient e_0): DS = the projection, DE = A DS."""
    rng = np.random.default_rng(5)
    tangent = np.linspace(-0.6, 0.8, N - 1)
    S = rng.normal(size=(N - 1, N - 1))
    A_tangent = S @ np.diag(tangent) @ np.linalg.inv(S)
    A = np.zeros((N, N))
    A[1:, 1:] = A_tangent
    projection = np.eye(N)
    projection[0, 0] = 0.0
    # The runs start off the section: their crossing z_s is the projection of the start.
    return (lambda d: np.concatenate([projection @ d, A @ projection @ d])), tangent


def _fake_event_columns(scenario=None, *, finished=None, **kwargs):
    from diagrams.stability import decision_clean_column

    P, _ = _known_section_map()
    records = [decision_clean_column(lambda d: (P(d), ()), i, N, size=kwargs["size"],
                                     min_size=kwargs["min_size"], reference=(),
                                     halving=kwargs["halving"]) for i in range(N)]
    merged = {"z_star": [0.0] * N, "p_star": [0.0] * N, "section_time_s": 12.3,
              "restart_time_s": 12.27, "stride_end_s": 13.6, "reference_decisions": [],
              "gradient": [1.0] + [0.0] * (N - 1),
              "coordinates": [f"c{i}" for i in range(N)], "section": "stand-in",
              "section_fields": {"event_value_m": 0.0, "support_side": "right",
                                 "restart_lead_s": 0.03},
              "records": records, "runs": 4 * N, "task_wall_s": [1.0], "warmup_wall_s": [0.5]}
    if finished is not None:
        finished.append(merged)
    return merged


def test_event_section_json_restricts_the_map_to_the_section(tmp_path, monkeypatch):
    import diagrams.stability as stability
    import diagrams.stability_cli as cli

    monkeypatch.setattr(stability, "walker_clean_columns", _fake_event_columns)
    out = tmp_path / "stab"
    assert cli.main(["--out", str(out), "--section", "event", "--halving"]) == 0
    data = json.loads((out / "stability.json").read_text())
    _, tangent = _known_section_map()
    got = np.array([complex(re, im) for re, im in data["floquet_multipliers"]])
    assert len(got) == N - 1  # on the section: one coordinate fewer
    np.testing.assert_allclose(np.sort(got.real), np.sort(tangent), atol=1e-9)
    assert data["section_kind"] == "event" and data["perturbation_size"] == 1e-3
    assert data["section"]["value_m"] == 0.0 and "crossed upward" in data["section"]["function"]
    assert data["floquet_max_abs"] == pytest.approx(0.8) and data["stable"] is True
    assert data["all_columns_clean"] is True and data["restriction_residual"] < 1e-9
    assert data["multiplier_change_at_half_perturbation"] < 1e-9
    assert data["columns"][0]["end_change_at_half"] < 1e-9
    del data["columns"][0]["end_change_at_half"], data["columns"][0]["start_change_at_half"]
    assert data["columns"][0] == {"coordinate": "c0", "h": 1e-3, "clean": True,
                                  "tried": [{"h": 1e-3, "clean": True}], "half_h": 5e-4,
                                  "half_clean": True}
    assert len(data["start_singular_values"]) == N - 1
    assert (out / "multipliers.png").stat().st_size > 1000


def test_interrupt_keeps_the_finished_tasks(tmp_path, monkeypatch, capsys):
    import diagrams.stability as stability
    import diagrams.stability_cli as cli

    def interrupted_after_one_task(scenario, *, finished=None, **kwargs):
        _fake_event_columns(scenario, finished=finished, **kwargs)
        raise KeyboardInterrupt

    monkeypatch.setattr(stability, "walker_clean_columns", interrupted_after_one_task)
    out = tmp_path / "stab"
    assert cli.main(["--out", str(out), "--section", "event"]) == 130
    err = capsys.readouterr().err.strip().splitlines()
    assert err[-1] == f"error: interrupted; the 1 finished task(s) are written to {out}/stability.json"
    data = json.loads((out / "stability.json").read_text())
    assert data["interrupted"] is True and data["floquet_multipliers"] is None
    assert len(data["finished_tasks"][0]["records"]) == N
    assert sorted(p.name for p in tmp_path.iterdir()) == ["stab"]

    def interrupted_at_once(scenario, *, finished=None, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(stability, "walker_clean_columns", interrupted_at_once)
    assert cli.main(["--out", str(tmp_path / "none"), "--section", "event"]) == 130
    assert capsys.readouterr().err.strip().splitlines()[-1] == "error: interrupted; no output written"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["stab"]


def _descendants(pid):
    parents = {}
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                with open(f"/proc/{entry}/stat") as f:
                    parents[int(entry)] = int(f.read().rsplit(")", 1)[1].split()[1])
            except (OSError, IndexError, ValueError):
                continue
    found, frontier = set(), {pid}
    while frontier:
        frontier = {c for c, p in parents.items() if p in frontier} - found
        found |= frontier
    return found


def _alive(pid):
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return False


@pytest.mark.slow
@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_signal_during_the_warmup_exits_130_and_leaves_nothing(tmp_path, signum):
    out = tmp_path / "stab"
    process = subprocess.Popen(
        [sys.executable, "-m", "diagrams.stability_cli", "--out", str(out), "--workers", "1",
         "--warmup-strides", "1"], cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
        text=True, start_new_session=True,
        # As a terminal starts it: SIGINT handled (a process started in the background of a
        # non-interactive shell inherits SIGINT ignored, and Python keeps it so).
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    try:
        assert "vls-stability:" in process.stderr.readline()
        # The worker process is up (the local cluster started: the resource tracker and the
        # worker), walking its warm-up.
        deadline = time.monotonic() + 120
        while len(_descendants(process.pid)) < 2 and time.monotonic() < deadline:
            time.sleep(0.2)
        time.sleep(5.0)
        children = _descendants(process.pid)
        assert children
        os.killpg(process.pid, signum)  # as Ctrl-C does: the whole process group
        _, stderr = process.communicate(timeout=60)
    finally:
        if process.poll() is None:
            process.kill()
    assert process.returncode == 130, stderr
    assert "Traceback" not in stderr
    assert stderr.strip().splitlines() == ["error: interrupted; no output written"]
    deadline = time.monotonic() + 5.0
    while any(_alive(pid) for pid in children) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert not [pid for pid in children if _alive(pid)], "processes left behind"
    assert list(tmp_path.iterdir()) == []
