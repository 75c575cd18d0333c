"""The figures and the table of a finished sweep (``vls-sweep``).

- Two grid keys (a study, or any ``--grid A=... --grid B=...``): heat maps
  over the two values, one cell per run, the first key down the rows and the
  second across: ``map_survival.png`` (survival time: the time of the fall,
  or the run's duration), and, in the cells where the walker did not fall,
  ``map_steps.png``, ``map_step_length.png`` and ``map_speed.png`` (cells of
  runs that fell are grey, runs that failed are crossed). The point the study
  marks (the paper's values), or else the base scenario's own, is drawn as a
  white star where it falls inside the grid (between cells when it is not
  one of the grid values), else named in the title; a point that spans one
  axis (the push study's unpushed walk, the same at every phase) is a dashed
  white line.
- One grid key: each outcome against it (``outcomes.png``).
- Random keys (or more than two grid keys): each outcome against each key,
  one panel per pair, runs that fell in red (``outcomes_vs_keys.png``).
- Keys varied alone (``--alone``): each outcome against each number key's
  change from its base value in per cent, one line per key through the
  base's run at 0 %, falls as red crosses (``outcomes_alone.png``); ``table.md`` starts with the region along each
  key: how far each side of the base's value every run walked.
- ``table.md``: every run (its swept values, whether it fell, survival,
  steps, step length, speed, error), and for two grid keys the survival time
  as a matrix and the edges: for each row, how far along the columns, on
  each side of the marked point, every run walked the whole duration (the
  push study: the largest backward and forward impulse survived at each
  phase).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from diagrams.studies import STUDIES, axis_for

__all__ = ["write_figures", "walk_edges", "alone_region", "FIGURE_NAMES"]

# Heat maps: (column, file, title, number format, only where it walks).
HEAT_MAPS = (
    ("survival_s", "map_survival.png", "survival time [s]", "{:.3g}", False),
    ("steps", "map_steps.png", "steps (leg exchanges)", "{:.0f}", True),
    ("mean_step_length_m", "map_step_length.png", "mean step length [m]", "{:.2f}", True),
    ("mean_speed_kmh", "map_speed.png", "mean speed [km/h]", "{:.2f}", True),
)
SCATTER_OUTCOMES = (
    ("survival_s", "survival [s]"), ("steps", "steps"), ("mean_step_length_m", "step [m]"),
    ("mean_speed_kmh", "speed [km/h]"), ("neck_limit_cycle_rms_m", "neck cycle RMS [m]"),
    ("mean_waist_height_m", "waist height [m]"))
FIGURE_NAMES = tuple(name for _, name, _, _, _ in HEAT_MAPS) + (
    "outcomes.png", "outcomes_vs_keys.png", "outcomes_alone.png")


def _number(value) -> float:
    if value is None:
        return math.nan
    try:
        return float(value)
    except (TypeError, ValueError):
        return math.nan


def _tick(value, scale: float) -> str:
    if isinstance(value, (bool, str)):
        return str(value)
    v = float(value) * scale
    return f"{v:.4g}"


def _fractional_index(values: list, target, log: bool) -> float | None:
    """Where ``target`` sits among the grid values, in cell units (None: not numeric / outside)."""
    if isinstance(target, (bool, str)) or target is None:
        return float(values.index(target)) if target in values else None
    numeric = np.array([float(v) for v in values])
    order = np.argsort(numeric)
    x, t = numeric[order], float(target)
    if log:
        if np.any(x <= 0) or t <= 0:
            return None
        x, t = np.log(x), math.log(t)
    if len(x) == 1:
        return 0.0 if t == x[0] else None
    if t < x[0] or t > x[-1]:
        return None
    return float(np.interp(t, x, order.astype(float)))


def _marked_point(spec, resolved, study):
    """{grid key: value} of the marked point (None: it spans that axis), and its label."""
    keys = [k for k, _ in spec.grid]
    point = {}
    for key in keys:
        if study is not None and key in study.marked:
            point[key] = study.marked[key]
        else:
            sets = dict(spec.sets)
            point[key] = sets.get(key, resolved[key].base_value)
    label = study.marked_label if study is not None else "base scenario"
    return point, label


def _heat_maps(out: Path, spec, resolved, rows: list[dict], duration_s: float) -> list[str]:
    import matplotlib.pyplot as plt
    from matplotlib.patches import Rectangle

    study = STUDIES.get(spec.study)
    (row_key, row_values), (col_key, col_values) = spec.grid
    row_axis = axis_for(row_key, study, spec.sets)
    col_axis = axis_for(col_key, study, spec.sets)
    point, point_label = _marked_point(spec, resolved, study)
    pi = _fractional_index(list(row_values), point[row_key], row_axis.log)
    pj = _fractional_index(list(col_values), point[col_key], col_axis.log)
    # A point that spans an axis is a line across it (None on that axis).
    line_across_rows = point[row_key] is None and pj is not None
    line_across_cols = point[col_key] is None and pi is not None
    cells = {}
    for row in rows:
        i = list(row_values).index(row[row_key])
        j = list(col_values).index(row[col_key])
        cells[(i, j)] = row
    written = []
    title_prefix = f"{spec.study} study" if spec.study else "sweep"
    for column, name, title, fmt, walking_only in HEAT_MAPS:
        grid = np.full((len(row_values), len(col_values)), np.nan)
        status = np.full(grid.shape, "", dtype=object)
        for (i, j), row in cells.items():
            if row.get("error"):
                status[i, j] = "error"
                continue
            if walking_only and row.get("fell"):
                status[i, j] = "fell"
                continue
            grid[i, j] = _number(row.get(column))
        fig, ax = plt.subplots(figsize=(max(4.5, 1.6 + 0.75 * len(col_values)),
                                        max(3.2, 1.8 + 0.55 * len(row_values))))
        cmap = plt.get_cmap("viridis").with_extremes(bad="0.85")
        vmin, vmax = (0.0, duration_s) if column == "survival_s" else (None, None)
        image = ax.imshow(np.ma.masked_invalid(grid), cmap=cmap, vmin=vmin, vmax=vmax,
                          origin="lower", aspect="auto")
        norm = image.norm  # viridis is light at the top: dark text there
        for i in range(grid.shape[0]):
            for j in range(grid.shape[1]):
                if status[i, j] == "error":
                    ax.text(j, i, "error", ha="center", va="center", fontsize=7, color="tab:red")
                elif status[i, j] == "fell":
                    ax.text(j, i, "fell", ha="center", va="center", fontsize=7, color="0.4")
                elif np.isfinite(grid[i, j]):
                    ax.text(j, i, fmt.format(grid[i, j]), ha="center", va="center", fontsize=7,
                            color="black" if float(norm(grid[i, j])) > 0.6 else "white")
                elif (i, j) not in cells:
                    ax.text(j, i, "not run", ha="center", va="center", fontsize=6, color="0.4")
        ax.set_xticks(range(len(col_values)), [_tick(v, col_axis.scale) for v in col_values],
                      rotation=45 if len(col_values) > 6 else 0)
        ax.set_yticks(range(len(row_values)), [_tick(v, row_axis.scale) for v in row_values])
        ax.set_xlabel(col_axis.label)
        ax.set_ylabel(row_axis.label)
        if pi is not None and pj is not None:
            on_cell = abs(pi - round(pi)) < 1e-9 and abs(pj - round(pj)) < 1e-9
            if on_cell:  # frame the cell, the star in its corner: its number stays readable
                ax.add_patch(Rectangle((pj - 0.5, pi - 0.5), 1, 1, fill=False, ec="white", lw=2.5))
                ax.plot(pj - 0.32, pi + 0.28, marker="*", ms=11, color="white", mec="black",
                        mew=0.8, ls="none")
            else:
                ax.plot(pj, pi, marker="*", ms=16, color="white", mec="black", mew=1.0, ls="none")
            note = f"\nwhite star: {point_label}"
        elif line_across_rows or line_across_cols:
            if line_across_rows:
                ax.axvline(pj, color="white", ls="--", lw=2.0)
            else:
                ax.axhline(pi, color="white", ls="--", lw=2.0)
            note = f"\ndashed line: {point_label}"
        else:
            shown = ", ".join("any" if point[k] is None else
                              f"{_tick(point[k], axis_for(k, study, spec.sets).scale)}"
                              for k in (row_key, col_key))
            note = (f"\n{point_label}: off the grid" if "(" in point_label
                    else f"\n{point_label} ({shown}): off the grid")
        subtitle = f"{spec.duration_s:g} s runs of '{spec.base}'"
        if walking_only:
            subtitle += "; grey: fell"
        ax.set_title(f"{title_prefix}: {title}\n{subtitle}{note}", fontsize=9)
        fig.colorbar(image, ax=ax, shrink=0.85)
        fig.tight_layout()
        fig.savefig(out / name, dpi=110)
        plt.close(fig)
        written.append(name)
    return written


def _value_axis(values):
    """Numbers for plotting a key's values (categories for booleans and strings) and tick labels."""
    if any(isinstance(v, (bool, str)) for v in values):
        categories = sorted({str(v) for v in values})
        return np.array([categories.index(str(v)) for v in values], dtype=float), categories
    return np.array([float(v) for v in values]), None


def _outcome_panels(out: Path, spec, rows: list[dict], keys: list[str], name: str) -> str:
    import matplotlib.pyplot as plt

    study = STUDIES.get(spec.study)
    ok = [r for r in rows if not r.get("error")]
    fig, axes = plt.subplots(len(SCATTER_OUTCOMES), len(keys), squeeze=False,
                             figsize=(3.2 * len(keys) + 0.6, 2.0 * len(SCATTER_OUTCOMES)))
    for j, key in enumerate(keys):
        axis = axis_for(key, study, spec.sets)
        x, categories = _value_axis([r[key] for r in ok])
        if categories is None:
            x = x * axis.scale
        fell = np.array([bool(r.get("fell")) for r in ok], dtype=bool)
        for i, (column, label) in enumerate(SCATTER_OUTCOMES):
            ax = axes[i, j]
            y = np.array([_number(r.get(column)) for r in ok])
            if len(spec.grid) == 1 and not spec.random:
                order = np.argsort(x)
                ax.plot(x[order], y[order], "-", color="0.6", lw=0.8)
            ax.plot(x[~fell], y[~fell], "o", ms=3, color="tab:blue", label="walked")
            ax.plot(x[fell], y[fell], "o", ms=3, color="tab:red", label="fell")
            if categories is not None:
                ax.set_xticks(range(len(categories)), categories)
            if axis.log:
                ax.set_xscale("log")
            if j == 0:
                ax.set_ylabel(label, fontsize=8)
            if i == len(SCATTER_OUTCOMES) - 1:
                ax.set_xlabel(axis.label, fontsize=8)
            ax.tick_params(labelsize=7)
            ax.grid(alpha=0.3)
    axes[0, 0].legend(fontsize=7)
    failed = len(rows) - len(ok)
    fig.suptitle(f"{len(rows)} runs of {spec.duration_s:g} s of '{spec.base}'"
                 + (f" ({failed} failed, not drawn)" if failed else ""), fontsize=9)
    fig.tight_layout()
    fig.savefig(out / name, dpi=110)
    plt.close(fig)
    return name


def _alone_runs(spec, rows: list[dict]) -> tuple[dict | None, dict]:
    """The centre's row (run 0) and {key: [rows that vary it alone, in the spec's order]}."""
    centre = next((r for r in rows if r["run_id"] == 0), None)
    by_key, run_id = {}, 1
    by_id = {r["run_id"]: r for r in rows}
    for key, values in spec.alone:
        by_key[key] = [by_id[i] for i in range(run_id, run_id + len(values)) if i in by_id]
        run_id += len(values)
    return centre, by_key


def _alone_panels(out: Path, spec, resolved: dict, rows: list[dict], name: str) -> str:
    """Each outcome against the change of each number key from its base value [%], one line per key.

    The centre (run 0) is every line's point at 0 %; runs that fell are red
    crosses; keys that are not numbers (or have a zero base value) are in
    table.md only.
    """
    import matplotlib.pyplot as plt

    centre, by_key = _alone_runs(spec, rows)
    fig, axes = plt.subplots(2, 3, squeeze=False, figsize=(13.0, 6.4))
    axes = axes.ravel()
    drawn = 0
    for key, _ in spec.alone:
        base = resolved[key].base_value
        if base is None or isinstance(base, (bool, str)) or base == 0:
            continue
        runs = [r for r in [centre, *by_key[key]] if r is not None and not r.get("error")]
        if not runs:
            continue
        change = np.array([100.0 * (float(r[key]) - base) / abs(base) for r in runs])
        fell = np.array([bool(r.get("fell")) for r in runs], dtype=bool)
        order = np.argsort(change, kind="stable")
        color = f"C{drawn % 10}"
        style = "-" if drawn < 10 else "--" if drawn < 20 else ":"
        for ax, (column, label) in zip(axes, SCATTER_OUTCOMES):
            y = np.array([_number(r.get(column)) for r in runs])
            ax.plot(change[order], y[order], style, marker="o", ms=3, color=color, lw=1.0,
                    label=key if column == SCATTER_OUTCOMES[0][0] else None)
            ax.plot(change[fell], y[fell], "x", ms=7, mew=1.5, color="tab:red")
        drawn += 1
    for ax, (_, label) in zip(axes, SCATTER_OUTCOMES):
        ax.axvline(0.0, color="0.5", lw=0.8)
        ax.set_ylabel(label, fontsize=8)
        ax.set_xlabel("change from the base value [%]", fontsize=8)
        ax.tick_params(labelsize=7)
        ax.grid(alpha=0.3)
    if drawn:
        fig.legend(loc="center left", bbox_to_anchor=(1.0, 0.5), fontsize=7,
                   title="key (red x: fell)", title_fontsize=7)
    failed = sum(1 for r in rows if r.get("error"))
    fig.suptitle(f"each key alone from '{spec.base}' (0 %: the base, run 0): {len(rows)} runs of "
                 f"{spec.duration_s:g} s" + (f" ({failed} failed, not drawn)" if failed else ""),
                 fontsize=9)
    fig.tight_layout()
    fig.savefig(out / name, dpi=110, bbox_inches="tight")
    plt.close(fig)
    return name


def alone_region(spec, resolved: dict, rows: list[dict]) -> list[dict] | None:
    """For keys varied alone: how far each side of the base value every run walked.

    Per key (in the spec's order): ``base`` (its value in the base scenario);
    going out from it on each side through the values tried there,
    ``down_to`` / ``up_to`` is the farthest such that the centre (run 0) and
    every value tried from the base out to it walked the whole duration (did
    not fall, no error), and ``falls_below`` / ``falls_above`` the next value
    out, the first that did not (None: every value tried walked, or none was
    tried on that side). A centre that falls gives None everywhere. Keys that
    are not numbers get ``walks`` ({value: True / False}) only. Returns None
    without ``spec.alone``.
    """
    if not spec.alone:
        return None
    centre, by_key = _alone_runs(spec, rows)
    centre_walked = _walked(centre)
    region = []
    for key, _ in spec.alone:
        base = resolved[key].base_value
        entry = {"key": key, "base": base,
                 "walks": {r[key]: _walked(r) for r in by_key[key]}}
        numeric = base is not None and not isinstance(base, (bool, str))
        if numeric:
            for side in ("down", "up"):
                tried = sorted((r for r in by_key[key]
                                if (r[key] < base if side == "down" else r[key] > base)),
                               key=lambda r: abs(r[key] - base))
                reached, fell_at = None, None
                if centre_walked:
                    reached = base
                    for r in tried:
                        if not _walked(r):
                            fell_at = r[key]
                            break
                        reached = r[key]
                entry["down_to" if side == "down" else "up_to"] = reached
                entry["falls_below" if side == "down" else "falls_above"] = fell_at
        region.append(entry)
    return region


def _relative(value, base) -> str:
    """value and its change from base in per cent: '0.675 (-10 %)'."""
    if value is None:
        return "-"
    shown = _markdown_value(value)
    if base in (None, 0) or isinstance(value, (bool, str)) or value == base:
        return shown
    return f"{shown} ({100.0 * (value - base) / abs(base):+.0f} %)"


def _alone_section(spec, resolved: dict, rows: list[dict]) -> list[str]:
    centre, _ = _alone_runs(spec, rows)
    outcome = ("missing" if centre is None else "failed" if centre.get("error")
               else f"fell at {centre.get('fell_at_s'):.2f} s" if centre.get("fell")
               else f"walked {spec.duration_s:g} s")
    lines = [f"Each key alone from the base (run 0, the base itself: {outcome}). Along each key, "
             f"each side of the base's value: the farthest value tried such that the base and every "
             f"value tried out to it walked the whole {spec.duration_s:g} s ('walks to'), and the "
             f"next one, where it did not ('falls at'); '-': none (every value tried walked, or "
             f"none was tried on that side):", "",
             "| key | base | falls at | walks down to | walks up to | falls at |",
             "|---|---|---|---|---|---|"]
    for e in alone_region(spec, resolved, rows):
        base = e["base"]
        if "down_to" in e:
            lines.append(f"| `{e['key']}` | {_markdown_value(base)} | "
                         f"{_relative(e['falls_below'], base)} | {_relative(e['down_to'], base)} | "
                         f"{_relative(e['up_to'], base)} | {_relative(e['falls_above'], base)} |")
        else:
            walks = ", ".join(f"{_markdown_value(v)}: {'walks' if ok else 'falls'}"
                              for v, ok in e["walks"].items())
            lines.append(f"| `{e['key']}` | {_markdown_value(base)} | {walks} | | | |")
    return lines + [""]


def _markdown_value(value) -> str:
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return ""
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, float):
        return f"{value:.4g}"
    return str(value).replace("|", "\\|")


def _walked(row) -> bool:
    return row is not None and not row.get("error") and row.get("fell") is False


def walk_edges(spec, resolved: dict, rows: list[dict]) -> list[dict] | None:
    """For a two-key grid: per row value, how far along the columns every run walked.

    Going out from the marked point's column value m (the study's, else the
    base scenario's) on each side, ``down_to`` / ``up_to`` is the farthest
    column value such that every run from m out to it walked the whole
    duration (did not fall, no error), and ``falls_below`` / ``falls_above``
    the next value out, the first where it did not (None: none on the grid).
    When m is a grid value its own run counts for both sides (a fall there:
    both edges None). Returns [{"row": value, "down_to", "falls_below",
    "up_to", "falls_above"}, ...] in row order, or None when the columns or m
    are not numbers (or m spans the columns).
    """
    if len(spec.grid) != 2 or spec.random:
        return None
    study = STUDIES.get(spec.study)
    (row_key, row_values), (col_key, col_values) = spec.grid
    point, _ = _marked_point(spec, resolved, study)
    m = point[col_key]
    if m is None or any(isinstance(v, (bool, str)) for v in [*col_values, m]):
        return None
    by_cell = {(r[row_key], r[col_key]): r for r in rows}
    edges = []
    for a in row_values:
        entry = {"row": a}
        centre_fell = m in col_values and not _walked(by_cell.get((a, m)))
        for side, outward in (("down", sorted((v for v in col_values if v <= m), reverse=True)),
                              ("up", sorted(v for v in col_values if v >= m))):
            reached, fell_at = None, None
            for v in outward:
                if centre_fell or not _walked(by_cell.get((a, v))):
                    fell_at = v
                    break
                reached = v
            entry["down_to" if side == "down" else "up_to"] = reached
            entry["falls_below" if side == "down" else "falls_above"] = fell_at
        edges.append(entry)
    return edges


def _table(out: Path, spec, resolved: dict, rows: list[dict]) -> None:
    keys = spec.swept_keys()
    columns = [*keys, "fell", "survival_s", "steps", "mean_step_length_m", "mean_speed_kmh",
               "neck_limit_cycle_rms_m", "error"]
    lines = [f"# {'Study ' + spec.study if spec.study else 'Sweep'}: {len(rows)} runs of "
             f"{spec.duration_s:g} s of `{spec.base}`", ""]
    if spec.sets:
        lines += ["Fixed: " + ", ".join(f"`{k}` = {v}" for k, v in spec.sets), ""]
    if spec.alone:
        lines += _alone_section(spec, resolved, rows)
    if len(spec.grid) == 2 and not spec.random:
        (rk, rv), (ck, cv) = spec.grid
        by_cell = {(r[rk], r[ck]): r for r in rows}
        lines += [f"Survival time [s] (rows `{rk}`, columns `{ck}`; 'error': the run failed):", "",
                  "| " + " | ".join([f"{rk} \\ {ck}", *(_markdown_value(v) for v in cv)]) + " |",
                  "|" + "---|" * (len(cv) + 1)]
        for a in rv:
            cells = []
            for b in cv:
                r = by_cell.get((a, b))
                cells.append("" if r is None else "error" if r.get("error")
                             else _markdown_value(r.get("survival_s")))
            lines.append("| " + " | ".join([_markdown_value(a), *cells]) + " |")
        lines.append("")
        edges = walk_edges(spec, resolved, rows)
        if edges is not None:
            study = STUDIES.get(spec.study)
            col_axis = axis_for(ck, study, spec.sets)
            point, label = _marked_point(spec, resolved, study)

            def shown(v):
                return "-" if v is None else _tick(v, col_axis.scale)

            lines += [f"Edges along {col_axis.label} (from the {label}'s value "
                      f"{_tick(point[ck], col_axis.scale)} out, each side: the farthest value such "
                      f"that every run up to it walked the whole {spec.duration_s:g} s, and the "
                      f"next value, where it did not; '-': none on the grid):", "",
                      f"| {rk} | falls at | walks down to | walks up to | falls at |",
                      "|---|---|---|---|---|"]
            for e in edges:
                lines.append(f"| {_markdown_value(e['row'])} | {shown(e['falls_below'])} | "
                             f"{shown(e['down_to'])} | {shown(e['up_to'])} | "
                             f"{shown(e['falls_above'])} |")
            lines.append("")
    lines += ["| run_id | " + " | ".join(columns) + " |", "|" + "---|" * (len(columns) + 1)]
    for r in rows:
        lines.append("| " + " | ".join([str(r["run_id"]), *(_markdown_value(r.get(c)) for c in columns)])
                     + " |")
    (out / "table.md").write_text("\n".join(lines) + "\n")


def write_figures(out, spec, resolved: dict, rows: dict, *, drm: bool = False) -> list[str]:
    """Writes the figures and table.md of a sweep into ``out``; returns the file names."""
    import matplotlib

    matplotlib.use("Agg")
    out = Path(out)
    ordered = [rows[k] for k in sorted(rows)]
    written = []
    if spec.alone:
        written.append(_alone_panels(out, spec, resolved, ordered, "outcomes_alone.png"))
    elif len(spec.grid) == 2 and not spec.random:
        written += _heat_maps(out, spec, resolved, ordered, spec.duration_s)
    elif len(spec.grid) == 1 and not spec.random:
        written.append(_outcome_panels(out, spec, ordered, spec.swept_keys(), "outcomes.png"))
    else:
        written.append(_outcome_panels(out, spec, ordered, spec.swept_keys(), "outcomes_vs_keys.png"))
    _table(out, spec, resolved, ordered)
    written.append("table.md")
    return written


if __name__ == "__main__":  # re-draw the figures of a finished sweep: python -m diagrams.sweep_figures DIR
    import sys

    from diagrams.scenario import load_scenario
    from diagrams.sweep import SweepSpec, resolve_keys
    from diagrams.sweep_cli import SWEEP_FILE, read_rows

    folder = Path(sys.argv[1])
    spec = SweepSpec.from_json(json.loads((folder / SWEEP_FILE).read_text())["spec"])
    base = load_scenario(spec.base)
    resolved = resolve_keys([k for k, _ in spec.sets] + spec.swept_keys(), base)
    print(write_figures(folder, spec, resolved, read_rows(folder)))
