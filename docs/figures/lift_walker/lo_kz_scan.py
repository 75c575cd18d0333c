"""The Kz scan of docs/lift_walker.md's section "Ordering the waist by Kz (sweeps lo01-lo06)".

    .venv/bin/python docs/figures/lift_walker/lo_kz_scan.py GAIT_SWEEP [DRM_SWEEP|-] [OUT.png]

GAIT_SWEEP is a Kz scan (a vls-sweep folder with runs.parquet; waist
height, support-knee flexion, step and speed), DRM_SWEEP the shorter scan
with `drm_monitor.enabled=true` (mean DRMSI and mean per-step RMSI range;
"-" or absent: those two panels are left empty). Either may be several
folders joined by commas (one line per folder, labelled by its name; the
ko scan of "Ordering the waist by Kz on the centred walker" draws its
damped scan over the undamped one this way).
Each may hold several lines (other swept keys): one line per value. Red x:
the run fell (its means are up to the fall). Writes lo_kz_scan.png next
to this script unless OUT.png is given.
"""

import json
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import pandas as pd  # noqa: E402

HERE = Path(__file__).resolve().parent
KZ = "controller.kp[2]"
SHORT = {"controller.support_knee_spring.flexion_rad": "theta0",
         "controller.support_knee_spring.stiffness_nm_per_rad": "k",
         "controller.desired_head_height_m": "zd",
         "controller.desired_head_speed_mps": "vd",
         "controller.swing_leg_planner.speed_gain_s": "sg",
         "controller.gravity_compensation.fraction": "f",
         "controller.head_speed_damping.damping_ns_per_m": "b"}


def lines(runs):
    """(label, runs sorted by Kz) per combination of the other swept keys."""
    others = [c for c in runs.columns if c.startswith("controller.") and c != KZ]
    others = [c for c in others if runs[c].nunique() > 1]
    if runs["sweep"].nunique() > 1:
        others = ["sweep"] + others
    if not others:
        yield "", runs.sort_values(KZ)
        return
    # dropna=False: a folder that does not sweep a key another one sweeps
    # has no value there, and is still drawn.
    for key, group in runs.groupby(others, dropna=False):
        key = key if isinstance(key, tuple) else (key,)
        label = ", ".join(v if n == "sweep" else "%s=%g" % (SHORT.get(n, n), v)
                          for n, v in zip(others, key) if n == "sweep" or pd.notna(v))
        yield label, group.sort_values(KZ)


def panel(axis, runs, column, ylabel, title):
    for label, group in lines(runs):
        axis.plot(group[KZ], group[column], "-o", ms=3, label=label or None)
        fell = group[group.fell.astype(bool)]
        axis.plot(fell[KZ], fell[column], "x", color="red", ms=8)
    axis.set_xlabel("Kz [N/m]")
    axis.set_ylabel(ylabel)
    axis.set_title(title, fontsize=8)
    axis.grid(alpha=0.3)


def describe(folders):
    """'NAME, D s' from each sweep's sweep.json."""
    return "; ".join("%s, %g s runs" % (folder.name, json.loads(
        (folder / "sweep.json").read_text())["spec"]["duration_s"]) for folder in folders)


def read(argument):
    """(runs of the comma-separated folders, with a 'sweep' column, their description)."""
    folders = [Path(name) for name in argument.split(",")]
    runs = pd.concat([pd.read_parquet(folder / "runs.parquet").assign(sweep=folder.name)
                      for folder in folders], ignore_index=True)
    return runs, describe(folders)


def main():
    drm_arg = sys.argv[2] if len(sys.argv) > 2 and sys.argv[2] != "-" else None
    out = Path(sys.argv[3]) if len(sys.argv) > 3 else HERE / "lo_kz_scan.png"
    gait, gait_s = read(sys.argv[1])
    fig, axes = plt.subplots(2, 3, figsize=(11, 6), dpi=90)
    panel(axes[0, 0], gait, "mean_waist_height_m", "mean waist height [m]", gait_s)
    panel(axes[0, 1], gait, "mean_knee_flexion_rad", "support-knee flexion [rad]", gait_s)
    panel(axes[0, 2], gait, "mean_step_length_m", "mean step [m]", gait_s)
    panel(axes[1, 0], gait, "mean_speed_kmh", "mean speed [km/h]", gait_s)
    if drm_arg is not None:
        drm, drm_s = read(drm_arg)
        panel(axes[1, 1], drm, "drmsi_mean", "mean DRMSI", drm_s)
        panel(axes[1, 2], drm, "rmsi_mean_step_range", "mean per-step RMSI range", drm_s)
    else:
        for axis in axes[1, 1:]:
            axis.text(0.5, 0.5, "DRM scan not run", ha="center", va="center",
                      transform=axis.transAxes)
            axis.set_axis_off()
    axes[0, 2].axhline(0.43, color="k", lw=0.8, ls="--")
    axes[1, 0].axhline(2.15, color="k", lw=0.8, ls="--")
    if axes[0, 0].get_legend_handles_labels()[0]:
        axes[0, 0].legend(fontsize=7)
    fig.suptitle("the Kz scan (red x: fell; dashed: the paper's 0.43 m, 2.15 km/h)",
                 fontsize=9)
    fig.tight_layout()
    fig.savefig(out)
    plt.close(fig)
    print("wrote", out)


if __name__ == "__main__":
    main()
