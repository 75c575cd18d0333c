"""`vls-gains`: DRM along the walk for the paper's three gains (paper section 5, Figs. 13-17).

    vls-gains --duration S --out DIR [--force] [--jobs N | --scheduler ADDRESS] [--transient-steps K]
              [--base SCENARIO | --scenarios LIST]

Runs one scenario (``--base``, default ``default``) at the paper's three
lifting gains, the high (Kp = diag[20, 290, 1100]), middle (diag[20, 290, 950])
and low (diag[20, 290, 900]) gain: the base's ``controller.kp[2]`` (Kz) set to
1100, 950 and 900 N/m (:data:`PAPER_GAINS`), every other value the base's, the
runs labelled ``high_gain``, ``middle_gain`` and ``low_gain``. Or, with
``--scenarios LIST`` (comma-separated names or YAML files, instead of
``--base``), runs those scenarios as they are, each labelled by
:func:`scenario_label`: ``--scenarios high_gain,middle_gain,low_gain`` is the
walker that was the default until 18 December 2026 (``compensated``) at its
three gain scenarios. Each run goes in its own process on the project's Dask
engine (diagrams/engine.py: a LocalCluster of ``--jobs`` worker processes,
default min(3, CPUs), or ``--scheduler ADDRESS``, an existing Dask cluster;
the runs are independent; a worker builds its scenario from a small value,
the scenario's name and the Kz), with the DRM monitor
(:mod:`systems.drm_monitor`) sampling every 3 ms, and writes into DIR:

- ``gains.json``: ``base`` (the ``--base`` scenario, ``null`` with
  ``--scenarios``) and per gain ``scenario`` (the scenario it ran), ``kp``
  (the gains it ran with), ``fell``, ``fell_at_s``, ``duration_s``, ``steps``,
  ``mean_step_length_m``, ``mean_speed_kmh`` (the definitions of ``vls-walk``),
  ``drmsi`` and ``rmsi`` (``mean``, ``min``, ``max`` after the transient),
  ``drmsi_mean_step_range`` and ``rmsi_mean_step_range`` (mean over the steps
  after the transient of max - min within the step), ``mean_waist_height_m``
  (the pelvis = waist frame origin, after the transient), ``wall_s``; plus
  the definitions used (``transient``, monitor parameters);
- ``fig14_drmsi.png``, ``fig15_rmsi.png``: DRMSI and RMSI against time up to
  15 s, three gains on each (paper Figs. 14, 15);
- ``fig16_drmsi_zoom.png``, ``fig17_rmsi_zoom.png``: the same around
  t = 13.5 s (13.5 +/- 1 s; the last 2 s when the run is shorter) (Figs. 16, 17);
- ``fig13a_high_gain.png``, ``fig13b_middle_gain.png``, ``fig13c_low_gain.png``:
  side views of the humanoid with its DRM ellipsoids at the joints (scaled
  for visibility) at comparable phases of one step for each gain: the middle
  of the support-foot-flat phase and the middle of the toe-pivot phase of the
  last complete step that starts before t = 13.5 s (for a run that fell: that
  ends at least 0.5 s before the fall) (Fig. 13 a-c);
- ``drm_<gain>.npz``: the logged DRM vector (names included) and gait vector.

Transient: the first ``--transient-steps`` leg exchanges (default 5, the
count ``vls-walk``'s cycle fraction skips); statistics use the samples after
that exchange. A run with fewer exchanges uses all its samples and says so
(``transient_removed: false``).

Bad input prints one ``error: ...`` line and exits with status 2, before any
walk (the scenarios, ``--base`` with ``--scenarios``, the duration's log
memory and the output folder are all checked first); the output folder follows diagrams/output.py (built in a
temporary sibling and renamed at the end, so it is either complete or
untouched; ``--force`` replaces only a folder this project wrote). A gain
that falls is a result (``fell: true``). Ctrl-C or SIGTERM cancels the walks
still running, ends the worker processes within a few seconds and exits with
status 130; the walks that had finished are written (``gains.json`` says
``"interrupted": true`` and lists the gains not finished), and nothing is
written when none had.
"""

from __future__ import annotations

import json
import math
import re
import sys
import time
from pathlib import Path

import numpy as np

from diagrams.cli import (
    INTERRUPTED_EXIT_STATUS, OneLineArgumentParser, StopRequests, exit_on_interrupt, quiet_drake_notices)
from diagrams.output import OutputError, prepare_output

__all__ = ["main", "run_gain", "gain_statistics", "gain_runs", "GAIN_SCENARIOS", "PAPER_GAINS",
           "FIGURE_FILES"]

GAIN_SCENARIOS = ("high_gain", "middle_gain", "low_gain")
# The paper's three lifting gains (section 5): label -> Kz = Kp[2] [N/m]
# (Kp = diag[20, 290, Kz]); --base runs its scenario at each.
PAPER_GAINS = {"high_gain": 1100.0, "middle_gain": 950.0, "low_gain": 900.0}
DEFAULT_BASE = "default"
GAIN_COLORS = {"high_gain": "tab:red", "middle_gain": "tab:green", "low_gain": "tab:blue"}
ZOOM_CENTRE_S = 13.5
ZOOM_HALF_WIDTH_S = 1.0
PLOT_UNTIL_S = 15.0
FIGURE_FILES = {
    "fig14": "fig14_drmsi.png",
    "fig15": "fig15_rmsi.png",
    "fig16": "fig16_drmsi_zoom.png",
    "fig17": "fig17_rmsi_zoom.png",
}
_FIG13_LETTERS = "abcdefghij"


# ---------------------------------------------------------------- one gain (worker process)
def _side_view(plant, context, humanoid) -> list[tuple[str, np.ndarray]]:
    """Polylines (kind, (k, 2) x-z points) of the humanoid, for a side view."""
    instance = humanoid.model_instance

    def point(body, p=(0.0, 0.0, 0.0)):
        X = plant.EvalBodyPoseInWorld(context, plant.GetBodyByName(body, instance))
        return (X @ np.asarray(p, dtype=float))[[0, 2]]

    params = humanoid.params
    lines = []
    for side in ("left", "right"):
        kind = f"leg.{side}"
        lines.append((kind, np.array([point("waist"), point(f"{side}_lower_leg"), point(f"{side}_foot")])))
        heel, toe = humanoid.p_FootHeel, humanoid.p_FootToe
        lines.append((f"foot.{side}", np.array([point(f"{side}_foot"), point(f"{side}_foot", heel),
                                                point(f"{side}_foot", toe), point(f"{side}_foot")])))
        hand_length = params.links["hand"].length
        lines.append((f"arm.{side}", np.array([point(f"{side}_upper_arm"), point(f"{side}_lower_arm"),
                                               point(f"{side}_hand"), point(f"{side}_hand", (0, 0, -hand_length))])))
        lines.append((f"shoulder.{side}", np.array([point("upper_body", (0, 0, params.links["upper_body"].length)),
                                                    point(f"{side}_upper_arm")])))
    lines.append(("trunk", np.array([point("waist"), point("middle_body"), point("upper_body"), point("head")])))
    head_length = params.links["head"].length
    centre = point("head", (0, 0, head_length / 2))
    angle = np.linspace(0, 2 * np.pi, 40)
    lines.append(("head", centre + (head_length / 2) * np.column_stack([np.cos(angle), np.sin(angle)])))
    return lines


def _snapshot(plant, context, humanoid, evaluator, support_side, toe_pivot, t, phase) -> dict:
    sample = evaluator.Evaluate(context, support_side, toe_pivot, t)
    ellipsoids = []
    for e in sample.drm_ellipsoids:
        ellipsoids.append({
            "label": e.label, "dimension": e.dimension, "centre_xz": e.p_WC[[0, 2]],
            "axes_xz": e.R_WE[[0, 2], :2], "radii": e.radii[:2]})
    return {"time": float(t), "phase": phase, "support_side": support_side,
            "toe_pivot": bool(toe_pivot), "lines": _side_view(plant, context, humanoid),
            "ellipsoids": ellipsoids, "drmsi": sample.drmsi, "rmsi": sample.rmsi}


def _pick_snapshot_times(t, toe_pivot, exchange_count, centre_s, fell: bool):
    """Indices of the snapshots: the middle of the longest support-flat run and
    of the longest toe-pivot run within one step (between two leg exchanges):
    the last complete step that starts at or before ``centre_s`` and shows both
    phases, and, when the run fell, ends at least 0.5 s before the fall (so
    that all gains are drawn in a walking step, not in the collapse). Falls
    back to the last step, then to the whole run."""
    starts = list(np.flatnonzero(np.diff(exchange_count) > 0) + 1)
    t_limit = (t[-1] - 0.5) if (fell and len(t)) else np.inf
    steps = [(a, b) for a, b in zip(starts[:-1], starts[1:]) if t[b - 1] <= t_limit]

    def both_phases(a, b):
        return toe_pivot[a:b].any() and (~toe_pivot[a:b].astype(bool)).any()

    candidates = [(a, b) for a, b in steps if t[a] <= centre_s and both_phases(a, b)]
    if not candidates:
        candidates = [(a, b) for a, b in steps if both_phases(a, b)]
    a, b = candidates[-1] if candidates else (0, len(t))
    picks = {}
    for phase, flag in (("support foot flat", 0), ("support toe pivot", 1)):
        run = np.flatnonzero(toe_pivot[a:b] == flag)
        base = a
        if len(run) == 0:
            run, base = np.flatnonzero(toe_pivot == flag), 0
        if len(run):
            # the longest contiguous run of this phase
            splits = np.split(run, np.flatnonzero(np.diff(run) > 1) + 1)
            longest = max(splits, key=len)
            picks[phase] = base + int(longest[len(longest) // 2])
    return picks


def scenario_label(name_or_file: str) -> str:
    """The name a scenario's files and gains.json entry get: the scenario name,
    or a YAML file's stem (``path/to/file.yaml`` -> ``file``), in safe characters."""
    stem = Path(name_or_file).stem if name_or_file.endswith((".yaml", ".yml")) or "/" in name_or_file \
        else name_or_file
    return re.sub(r"[^A-Za-z0-9_.-]", "_", stem) or "scenario"


def gain_scenario(name: str, kz: float | None = None):
    """The scenario of one run: ``name`` (a name or a YAML file) loaded, with
    its lifting gain ``controller.kp[2]`` set to ``kz`` when given (validated)
    and the DRM monitor on. Raises ScenarioError naming the file and key."""
    from diagrams.scenario import load_scenario, validate_scenario

    scenario = load_scenario(name)
    if kz is not None:
        kp = list(scenario.controller.kp)
        kp[2] = float(kz)
        scenario.controller.kp = kp
    scenario.drm_monitor.enabled = True
    return validate_scenario(scenario)


def run_gain(name: str, duration_s: float, kz: float | None = None, label: str | None = None) -> dict:
    """Simulates one scenario (a name or a YAML file; its Kz = ``controller.kp[2]``
    set to ``kz`` when given) with the DRM monitor; returns plain arrays
    (picklable), named ``label`` (default :func:`scenario_label` of ``name``)."""
    from diagrams.analysis import step_metrics
    from diagrams.simulate import simulate_walk

    scenario = gain_scenario(name, kz)
    walk = simulate_walk(scenario, duration_s)
    if walk.stopped == "KeyboardInterrupt":
        raise KeyboardInterrupt
    handles, root = walk.handles, walk.root_context
    monitor = handles.extras["drm_monitor"]
    plant = handles.plant
    humanoid = handles.humanoid
    instance = humanoid.model_instance
    waist = plant.GetBodyByName("waist", instance)
    failure, wall = walk.failure, walk.wall_s

    drm_log = handles.loggers["drm_vector"].FindLog(root)
    state_log = handles.loggers["state"].FindLog(root)
    gait_log = handles.loggers["gait_vector"].FindLog(root)
    t = drm_log.sample_times()
    drm = drm_log.data().T
    ts = state_log.sample_times()
    x = state_log.data().T
    # Align the state and gait logs to the DRM samples (same period; nearest previous).
    k_state = np.clip(np.searchsorted(ts, t, side="right") - 1, 0, max(len(ts) - 1, 0))
    tg = gait_log.sample_times()
    k_gait = np.clip(np.searchsorted(tg, t, side="right") - 1, 0, max(len(tg) - 1, 0))
    gait = gait_log.data().T[k_gait] if len(tg) else np.zeros((len(t), 5))
    x = x[k_state]

    scratch = plant.CreateDefaultContext()
    feet = {side: plant.GetBodyByName(f"{side}_foot", instance) for side in ("left", "right")}
    foot_x = {side: np.zeros(len(t)) for side in feet}
    waist_W = np.zeros((len(t), 3))
    for k in range(len(t)):
        plant.SetPositionsAndVelocities(scratch, instance, x[k])
        waist_W[k] = plant.EvalBodyPoseInWorld(scratch, waist).translation()
        for side, body in feet.items():
            foot_x[side][k] = plant.EvalBodyPoseInWorld(scratch, body).translation()[0]
    exchange_count = np.round(gait[:, 3]).astype(int)
    support_is_left = gait[:, 1]
    steps, lengths, speed, _ = step_metrics(t, exchange_count, support_is_left, foot_x, waist_W[:, 0])

    names = monitor.vector_names()
    toe = np.round(drm[:, names.index("toe_pivot")]).astype(int)
    snapshots = []
    picks = _pick_snapshot_times(t, toe, exchange_count, ZOOM_CENTRE_S, walk.fell_at_s is not None)
    for phase, k in picks.items():
        plant.SetPositionsAndVelocities(scratch, instance, x[k])
        side = "left" if drm[k, names.index("support_is_left")] > 0.5 else "right"
        snapshots.append(_snapshot(plant, scratch, humanoid, monitor.evaluator, side,
                                   bool(toe[k]), t[k], phase))
    return {
        "name": label or scenario_label(name),
        "scenario": name,
        "kp": list(scenario.controller.kp),
        "t": t, "drm": drm, "names": names, "gait": gait,
        "waist_z": waist_W[:, 2], "exchange_count": exchange_count,
        "fell": walk.fell_at_s is not None, "fell_at_s": walk.fell_at_s, "fall_reason": walk.fall_reason,
        "failure": failure,
        "duration_s": float(root.get_time()),
        "steps": int(steps),
        "step_lengths_m": [float(v) for v in lengths],
        "mean_speed_kmh": None if speed is None else 3.6 * float(speed),
        "wall_s": wall,
        "snapshots": snapshots,
        "monitor_params": {
            "period_s": monitor.params.period_s,
            "link_joints": list(monitor.params.link_joints),
            "link_rows": list(monitor.params.link_rows),
            "task_rows": list(monitor.params.task_rows),
            "task_point_m": list(monitor.params.task_point_m),
            "scale": monitor.params.scale,
            "shape_index_dimensions": monitor.params.shape_index_dimensions,
        },
    }


# ---------------------------------------------------------------- statistics
def _stats(values: np.ndarray) -> dict | None:
    if len(values) == 0:
        return None
    return {"mean": float(np.mean(values)), "min": float(np.min(values)), "max": float(np.max(values))}


def gain_statistics(run: dict, transient_steps: int) -> dict:
    """The gains.json entry of one run (see the module docstring)."""
    t, drm, names = run["t"], run["drm"], run["names"]
    exchange_count = run["exchange_count"]
    drmsi = drm[:, names.index("drmsi")] if len(t) else np.zeros(0)
    rmsi = drm[:, names.index("rmsi")] if len(t) else np.zeros(0)
    starts = np.flatnonzero(np.diff(exchange_count) > 0) + 1
    removed = len(starts) >= transient_steps and transient_steps > 0
    first = int(starts[transient_steps - 1]) if removed else 0
    if transient_steps == 0:
        removed = True
    after = slice(first, len(t))
    # Steps after the transient: between successive exchanges.
    bounds = [b for b in starts if b >= first]
    ranges_drmsi, ranges_rmsi = [], []
    for a, b in zip(bounds[:-1], bounds[1:]):
        ranges_drmsi.append(float(np.ptp(drmsi[a:b])))
        ranges_rmsi.append(float(np.ptp(rmsi[a:b])))
    lengths = run["step_lengths_m"]
    return {
        "scenario": run["scenario"],
        "kp": run["kp"],
        "fell": run["fell"],
        "fell_at_s": run["fell_at_s"],
        "fall_reason": run["fall_reason"],
        "failure": run["failure"],
        "duration_s": run["duration_s"],
        "steps": run["steps"],
        "mean_step_length_m": float(np.mean(lengths)) if lengths else None,
        "mean_speed_kmh": run["mean_speed_kmh"],
        "transient_removed": bool(removed),
        "transient_end_s": float(t[first]) if len(t) else None,
        "samples_after_transient": int(len(t) - first),
        "drmsi": _stats(drmsi[after]),
        "rmsi": _stats(rmsi[after]),
        "drmsi_mean_step_range": float(np.mean(ranges_drmsi)) if ranges_drmsi else None,
        "rmsi_mean_step_range": float(np.mean(ranges_rmsi)) if ranges_rmsi else None,
        "steps_in_step_ranges": len(ranges_drmsi),
        "mean_waist_height_m": float(np.mean(run["waist_z"][after])) if len(t) > first else None,
        "wall_s": run["wall_s"],
        "fig13_snapshots": [
            {"time_s": snap["time"], "phase": snap["phase"], "support_side": snap["support_side"],
             "drmsi": snap["drmsi"], "rmsi": snap["rmsi"],
             "drm_ellipsoids": [{"label": e["label"], "dimension": int(e["dimension"]),
                                 "radii": [float(r) for r in np.asarray(e["radii"])[:e["dimension"]]]}
                                for e in snap["ellipsoids"]]}
            for snap in run["snapshots"]],
    }


# ---------------------------------------------------------------- figures
def _time_series_figure(path: Path, runs: list[dict], index_name: str, title: str, window,
                        shade_toe_pivot: bool = False) -> None:
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(12, 4))
    for run in runs:
        t = run["t"]
        if len(t) == 0:
            continue
        color = GAIN_COLORS.get(run["name"])
        values = run["drm"][:, run["names"].index(index_name)]
        mask = (t >= window[0]) & (t <= window[1])
        label = f"{run['name']} Kp = diag{[int(k) if float(k).is_integer() else k for k in run['kp']]}"
        if run["fell"]:
            label += f", fell at {run['fell_at_s']:.2f} s"
        ax.plot(t[mask], values[mask], lw=0.8, color=color, label=label)
        if shade_toe_pivot and mask.any():
            # Support toe-pivot phases (q1 present): where the knee's ellipse appears.
            toe = run["drm"][:, run["names"].index("toe_pivot")] > 0.5
            edges = np.flatnonzero(np.diff(np.concatenate([[0], toe[mask].astype(int), [0]])))
            tm = t[mask]
            for a, b in zip(edges[0::2], edges[1::2]):
                ax.axvspan(tm[a], tm[b - 1], color=color, alpha=0.08, lw=0)
    ax.set_xlim(*window)
    ax.set_xlabel("t [s]")
    ax.set_ylabel(f"{index_name.upper()} (eq. 25, dimensionless;\nsingular values x100)")
    ax.set_title(title, loc="left", fontsize=10)
    ax.grid(alpha=0.3)
    if shade_toe_pivot:
        from matplotlib.patches import Patch
        ax.plot([], [], " ", label="shaded: the support foot on its toe (q1)")
        handles, labels = ax.get_legend_handles_labels()
        handles[-1] = Patch(facecolor="0.5", alpha=0.2)
        ax.legend(handles, labels, fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0),
                  frameon=False)
    else:
        # Beside the axes, so that it covers no curve.
        ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0), frameon=False)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def _zoom_window(duration_s: float) -> tuple[float, float]:
    lo, hi = ZOOM_CENTRE_S - ZOOM_HALF_WIDTH_S, ZOOM_CENTRE_S + ZOOM_HALF_WIDTH_S
    if duration_s >= hi:
        return lo, hi
    return max(0.0, duration_s - 2 * ZOOM_HALF_WIDTH_S), max(duration_s, 1e-3)


SNAPSHOT_LARGEST_DRAWN_M = 0.15


def snapshot_drawing_scale(runs: list[dict]) -> float:
    """One drawing scale for every Fig. 13 panel (so the gains compare): the
    largest scaled DRM radius over all snapshots is drawn 0.15 m long
    [m per unit of scaled radius, (m/s^2)/(N m)]."""
    largest = max((float(np.max(e["radii"])) for run in runs for snap in run["snapshots"]
                   for e in snap["ellipsoids"]), default=0.0)
    return SNAPSHOT_LARGEST_DRAWN_M / largest if largest > 0 else 1.0


def _snapshot_figure(path: Path, run: dict, letter: str, scale: float) -> None:
    import matplotlib.pyplot as plt
    from matplotlib.patches import Polygon

    snapshots = run["snapshots"]
    fig, axes = plt.subplots(1, max(len(snapshots), 1), figsize=(5 * max(len(snapshots), 1), 6))
    axes = np.atleast_1d(axes)
    max_r = np.inf
    for ax, snap in zip(axes, snapshots):
        ax.axhline(0.0, color="0.5", lw=1.0)
        for kind, xy in snap["lines"]:
            part, _, side = kind.partition(".")
            swing = part in ("leg", "foot") and side != snap["support_side"]
            ax.plot(xy[:, 0], xy[:, 1], "-", color="0.6" if swing else "0.15", lw=2.0 if "leg" in kind else 1.5)
        for e in snap["ellipsoids"]:
            c = np.asarray(e["centre_xz"])
            r = np.minimum(np.asarray(e["radii"]) * scale, max_r)
            u = np.asarray(e["axes_xz"])
            if e["dimension"] >= 2:
                angle = np.linspace(0, 2 * np.pi, 60)
                pts = c + np.outer(np.cos(angle), r[0] * u[:, 0]) + np.outer(np.sin(angle), r[1] * u[:, 1])
                ax.add_patch(Polygon(pts, closed=True, facecolor=(0.9, 0.1, 0.1, 0.35), edgecolor="tab:red"))
            elif e["dimension"] == 1:
                ends = np.array([c - r[0] * u[:, 0], c + r[0] * u[:, 0]])
                ax.plot(ends[:, 0], ends[:, 1], "-", color="tab:red", lw=2.5)
            ax.plot(*c, "o", color="tab:red", ms=3)
            radii_text = ", ".join(f"{v:.3g}" for v in np.asarray(e["radii"])[:e["dimension"]])
            ax.annotate(f"{e['label'].replace('support_', '')} {e['dimension']}-D"
                        + (f" ({radii_text})" if radii_text else ""), c, fontsize=6,
                        xytext=(4, 4), textcoords="offset points")
        ax.set_aspect("equal")
        ax.set_xlabel("x [m]")
        ax.set_ylabel("z [m]")
        ax.set_title(f"t = {snap['time']:.2f} s, {snap['phase']}\n"
                     f"support {snap['support_side']}, DRMSI {snap['drmsi']:.0f}", fontsize=9)
        ax.grid(alpha=0.3)
    if not snapshots:
        axes[0].text(0.5, 0.5, "no samples", ha="center", transform=axes[0].transAxes)
    name = run["name"] if run["name"] == scenario_label(run["scenario"]) else f"{run['name']} ({run['scenario']})"
    fig.suptitle(f"Fig. 13({letter}) {name}: DRM ellipsoids at the joints "
                 f"(drawn {scale:.3g} m per (m/s^2)/(N m) x100; support leg dark)", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def write_outputs(folder: Path, runs: list[dict], *, duration_s: float, transient_steps: int,
                  letters=None, not_finished=(), base: str | None = None) -> dict:
    """gains.json, the figures and the npz logs into ``folder``; returns the JSON dict.

    letters: Fig. 13's panel letter of each run (default a, b, c in order);
    not_finished: the gains an interrupt stopped (recorded in gains.json);
    base: the scenario run at the paper's gains (``--base``; None: explicit scenarios).
    """
    import matplotlib

    matplotlib.use("Agg")
    files = {}
    until = (0.0, min(PLOT_UNTIL_S, max(duration_s, 1e-3)))
    zoom = _zoom_window(duration_s)
    of = f" of {base}" if base else ""
    _time_series_figure(folder / FIGURE_FILES["fig14"], runs, "drmsi", f"DRMSI along the walk{of} (paper Fig. 14)",
                        until)
    _time_series_figure(folder / FIGURE_FILES["fig15"], runs, "rmsi", f"RMSI along the walk{of} (paper Fig. 15)",
                        until)
    _time_series_figure(folder / FIGURE_FILES["fig16"], runs, "drmsi",
                        f"DRMSI{of}, {zoom[0]:.1f} to {zoom[1]:.1f} s (paper Fig. 16; shaded: support toe pivot)",
                        zoom, shade_toe_pivot=True)
    _time_series_figure(folder / FIGURE_FILES["fig17"], runs, "rmsi",
                        f"RMSI{of}, {zoom[0]:.1f} to {zoom[1]:.1f} s (paper Fig. 17; shaded: support toe pivot)",
                        zoom, shade_toe_pivot=True)
    files.update(FIGURE_FILES)
    scale = snapshot_drawing_scale(runs)
    for letter, run in zip(letters or _FIG13_LETTERS, runs):
        name = f"fig13{letter}_{run['name']}.png"
        _snapshot_figure(folder / name, run, letter, scale)
        files[f"fig13{letter}"] = name
        np.savez_compressed(folder / f"drm_{run['name']}.npz", t=run["t"], drm_vector=run["drm"],
                            drm_vector_names=np.array(run["names"]), gait_vector=run["gait"],
                            waist_z=run["waist_z"])
    summary = {
        "base": base,
        "duration_s": duration_s,
        "transient": {"steps": transient_steps,
                      "definition": "statistics after the transient_steps-th leg exchange; "
                                    "per-step range = max - min between successive exchanges"},
        "monitor": runs[0]["monitor_params"] if runs else None,
        "figures": files,
        "fig13_drawing_scale_m_per_unit": scale,
        "gains": {run["name"]: gain_statistics(run, transient_steps) for run in runs},
        "interrupted": bool(not_finished),
        "not_finished": list(not_finished),
    }
    (folder / "gains.json").write_text(json.dumps(summary, indent=2) + "\n")
    return summary


# ---------------------------------------------------------------- command line
def _parser() -> OneLineArgumentParser:
    parser = OneLineArgumentParser(
        prog="vls-gains",
        description="DRM along the walk for the paper's high, middle and low gains (Figs. 13-17): "
                    "one scenario (--base) at Kz = Kp[2] = 1100, 950 and 900 N/m, or the scenarios "
                    "of --scenarios as they are.")
    parser.add_argument("--duration", type=float, required=True, help="simulated time per gain [s]")
    parser.add_argument("--out", required=True, help="output folder")
    parser.add_argument("--force", action="store_true",
                        help="replace an existing output folder (one that vls-drm wrote)")
    engine = parser.add_mutually_exclusive_group()
    engine.add_argument("--jobs", type=int, default=None,
                        help="worker processes of the local Dask cluster (default: min(3, CPU count))")
    engine.add_argument("--scheduler", default=None,
                        help="run on an existing Dask scheduler, tcp://HOST:PORT (docs/sweep.md)")
    parser.add_argument("--transient-steps", type=int, default=5,
                        help="leg exchanges removed as the transient before statistics (default 5)")
    which = parser.add_mutually_exclusive_group()
    which.add_argument("--base", default=None,
                       help=f"the scenario (a name or a YAML file) run at the paper's three gains, its "
                            f"controller.kp[2] set to 1100 / 950 / 900 N/m, labelled high_gain / "
                            f"middle_gain / low_gain (default: {DEFAULT_BASE}, the shipped default walker)")
    which.add_argument("--scenarios", default=None,
                       help="instead of --base: comma-separated scenario names or YAML files, run as "
                            "they are, each named after its name or file stem (the walker that was "
                            "the default until 18 December 2026: high_gain,middle_gain,low_gain)")
    return parser


def gain_runs(args) -> list[dict]:
    """The runs asked for, as small picklable values: [{"label", "scenario", "kz"}]
    (``kz`` None: the scenario's own gains)."""
    if args.scenarios is None:
        base = args.base if args.base is not None else DEFAULT_BASE
        if not base.strip():
            raise ValueError("--base names no scenario")
        return [{"label": label, "scenario": base, "kz": kz} for label, kz in PAPER_GAINS.items()]
    names = [n.strip() for n in args.scenarios.split(",") if n.strip()]
    if not names:
        raise ValueError("--scenarios names no scenario")
    if len(set(names)) != len(names):
        raise ValueError(f"--scenarios repeats a name: {args.scenarios}")
    labels = [scenario_label(n) for n in names]
    if len(set(labels)) != len(labels):
        raise ValueError(f"--scenarios: two scenarios would write the same files ({', '.join(labels)})")
    return [{"label": label, "scenario": name, "kz": None} for label, name in zip(labels, names)]


def _check_args(args):
    """Every check before any walk: returns (the runs of :func:`gain_runs`, prepared output)."""
    from diagrams.scenario import check_walk_duration

    if not (math.isfinite(args.duration) and args.duration > 0):
        raise ValueError(f"--duration must be a positive number of seconds, got {args.duration:g}")
    if args.jobs is not None and args.jobs < 1:
        raise ValueError(f"--jobs must be >= 1, got {args.jobs}")
    if args.transient_steps < 0:
        raise ValueError(f"--transient-steps must be >= 0, got {args.transient_steps}")
    runs = gain_runs(args)
    for run in runs:
        scenario = gain_scenario(run["scenario"], run["kz"])  # ScenarioError names the file and key
        check_walk_duration(scenario, args.duration, option="--duration")
    output = prepare_output(args.out, force=args.force, program="vls-gains")
    return runs, output


def _run_gain_task(payload: dict) -> dict:
    """The engine's task (diagrams/engine.py), in a worker: {"label", "scenario", "kz",
    "duration_s"} -> run_gain's result (the worker loads the scenario itself)."""
    quiet_drake_notices()
    return run_gain(payload["scenario"], payload["duration_s"], kz=payload["kz"], label=payload["label"])


def _run_all(specs, duration_s: float, engine, runs: dict, poll) -> None:
    """Runs every scenario on the engine, filling ``runs`` as they finish.

    The engine's local worker processes ignore SIGINT: a Ctrl-C reaching the
    whole process group interrupts this process alone, which cancels what is
    pending and closes the cluster (the workers end with it). poll: the
    engine's stop check while it waits (StopRequests.raise_if_requested).
    """
    payloads = [{**spec, "duration_s": duration_s} for spec in specs]
    for result in engine.map_unordered(_run_gain_task, payloads, key_prefix="vls-gain", poll=poll):
        if result.error:
            raise RuntimeError(f"{result.payload['label']}: {result.error}")
        run = result.value
        runs[result.payload["label"]] = run
        outcome = (f"fell at {run['fell_at_s']:.2f} s" if run["fell"]
                   else f"FAILED at {run['duration_s']:.2f} s ({run['failure']})" if run["failure"]
                   else f"walked {run['duration_s']:.2f} s")
        print(f"  {run['name']}: {outcome}, {run['steps']} steps, wall {run['wall_s']:.1f} s",
              flush=True)


@exit_on_interrupt
def main(argv=None) -> int:
    args = _parser().parse_args(argv)
    from diagrams.scenario import ScenarioError

    try:
        specs, output = _check_args(args)
    except (ValueError, ScenarioError) as e:  # OutputError is a ValueError
        print(f"error: {e}", file=sys.stderr)
        return 2
    from diagrams.engine import Engine, EngineError, default_worker_count

    if args.scheduler is None:
        jobs = args.jobs if args.jobs is not None else min(3, default_worker_count())
        engine = Engine(workers=min(jobs, len(specs)))
    else:
        engine = Engine(scheduler=args.scheduler)
    base = specs[0]["scenario"] if args.scenarios is None else None
    wall0 = time.perf_counter()
    runs = {}
    # A Ctrl-C (or SIGTERM) raises KeyboardInterrupt at once, and is also
    # recorded: one that Python loses (raised in a garbage-collector callback)
    # is raised by the engine's poll instead (diagrams.cli.StopRequests).
    with output as stage, StopRequests(interrupt_at_once=True) as stop:
        try:
            engine.start()
        except EngineError as e:
            print(f"error: {e}", file=sys.stderr)
            output.discard()
            return 2
        try:
            where = (f"{engine.worker_count()} worker process(es)" if engine.is_local
                     else f"the Dask scheduler at {args.scheduler}")
            what = (", ".join(spec["label"] for spec in specs) if base is None else
                    f"{base} at " + ", ".join(f"{s['label']} (Kz {s['kz']:g})" for s in specs))
            print(f"vls-gains: {what} for {args.duration:g} s each on {where}", flush=True)
            _run_all(specs, args.duration, engine, runs, poll=stop.raise_if_requested)
            interrupted = False
        except KeyboardInterrupt:
            engine.close(abort=True)  # end the workers now
            if not runs:
                raise  # nothing finished: nothing is written
            interrupted = True
        except BaseException:
            engine.close(abort=True)  # a failed walk: end the workers now
            raise
        else:
            engine.close()
        labels = [spec["label"] for spec in specs]
        finished = [label for label in labels if label in runs]
        summary = write_outputs(
            stage, [runs[label] for label in finished], duration_s=args.duration,
            transient_steps=args.transient_steps,
            letters=[_FIG13_LETTERS[labels.index(label)] for label in finished],
            not_finished=[label for label in labels if label not in runs], base=base)
    if interrupted:
        print(f"error: interrupted; the finished walks ({', '.join(finished)}) are written to "
              f"{args.out}", file=sys.stderr)
        return INTERRUPTED_EXIT_STATUS
    for name, entry in summary["gains"].items():
        d = entry["drmsi"] or {}
        r = entry["rmsi"] or {}
        print(f"  {name}: DRMSI mean {d.get('mean', float('nan')):.1f} "
              f"[{d.get('min', float('nan')):.1f}, {d.get('max', float('nan')):.1f}], "
              f"RMSI mean {r.get('mean', float('nan')):.2f}, waist {entry['mean_waist_height_m'] or float('nan'):.3f} m")
    print(f"wrote {args.out} in {time.perf_counter() - wall0:.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
