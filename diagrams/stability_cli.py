"""vls-stability: Floquet multipliers of a scenario's walk (stride map, central differences).

    vls-stability --scenario NAME --out DIR [--section {event,delay}] [--perturbation H]
                  [--halving] [--warmup-strides N] [--section-value M] [--restart-lead S]
                  [--min-perturbation H] [--section-delay S] [--workers N] [--force]

Walks the scenario to the Poincare section closing stride N (the steady walk,
its section state is the fixed point estimate z*), runs one stride from z* +-
h_i e_i for each of the 39 section coordinates (diagrams/stability.py; the runs
are spread over --workers processes, each building its own diagram), and
writes into DIR (built in a temporary sibling folder, renamed at the end).

The columns are decision-clean: each column's step starts at H and is
divided by 4 (down to --min-perturbation) until both perturbed strides take
the unperturbed stride's gait-state decisions (exchanges, support side, toe
pivot, each foot's heel and toe contact flags) at the same 3 ms updates; the
Jacobian is that of the smooth piece of the stride map that holds z*.

Sections (docs/stability.md): ``delay`` (the default: --section-delay after
the exchange) and ``event`` (the base crossing the support foot's forward
position plus --section-value, located between the 1 ms plant samples, the
map restricted to the section's tangent space).

- ``stability.json``: ``floquet_multipliers`` ([re, im] pairs, by decreasing
  modulus), ``floquet_max_abs``, ``stable``, ``perturbation_size``, the
  section definition and coordinates, z*, the return residual |P(z*) - z*|,
  the columns (each one's step and whether it is clean), the Jacobian, wall
  times; with ``--halving`` also the multipliers at h_i / 2 and
  ``multiplier_change_at_half_perturbation`` (largest distance between the two
  sets matched one to one);
- ``multipliers.png``: the multipliers against the unit circle.

Ctrl-C or SIGTERM: exit 130 with one line; the tasks that had finished (each
worker's share of the columns) are written to ``stability.json`` with
``"interrupted": true`` and no multipliers (a Jacobian needs every column);
when none had finished, nothing is written.

``--force`` replaces only a folder this project wrote (diagrams/output.py).

Method and section: docs/stability.md.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

import numpy as np

from diagrams.cli import StopRequests, exit_on_interrupt


class CliError(Exception):
    """Bad input: one line, exit 2."""


def _parse(argv):
    from diagrams.cli import OneLineArgumentParser

    parser = OneLineArgumentParser(prog="vls-stability", description=__doc__.split("\n")[0])
    parser.add_argument("--scenario", default="default", help="scenario name or YAML file")
    parser.add_argument("--out", required=True, help="output folder")
    parser.add_argument("--section", choices=("delay", "event"), default="delay",
                        help="delay: a fixed time after the exchange (default); event: the base "
                             "crossing the support foot (docs/stability.md: its restriction "
                             "to the section is ill-conditioned)")
    parser.add_argument("--perturbation", type=float, default=1.0e-3,
                        help="the first central-difference step H of each column, in the "
                             "coordinates' units (m, rad, m/s, rad/s; default 1e-3)")
    parser.add_argument("--min-perturbation", type=float, default=1.0e-6,
                        help="the smallest step a column may shrink to (default 1e-6)")
    parser.add_argument("--section-value", type=float, default=0.0,
                        help="event: base x - support foot x at the section [m] (default 0)")
    parser.add_argument("--restart-lead", type=float, default=0.03,
                        help="event: the runs start this long before the crossing [s] "
                             "(default 0.03)")
    parser.add_argument("--halving", action="store_true",
                        help="also run each column at half its step and report how much the "
                             "multipliers change")
    parser.add_argument("--warmup-strides", type=int, default=10,
                        help="strides walked before the section (default 10: the paper's "
                             "20 transient steps)")
    parser.add_argument("--section-delay", type=float, default=0.15,
                        help="section time after the closing exchange t1 [s] (default 0.15)")
    parser.add_argument("--max-stride", type=float, default=3.0,
                        help="a perturbed stride longer than this fails [s]")
    parser.add_argument("--workers", type=int, default=2,
                        help="worker processes of the local Dask cluster (default 2)")
    parser.add_argument("--scheduler", default=None,
                        help="address of an existing Dask scheduler (tcp://HOST:PORT) instead "
                             "of a local cluster")
    parser.add_argument("--force", action="store_true",
                        help="replace DIR if it holds a previous vls-stability result")
    return parser.parse_args(argv)


def _check(args):
    from diagrams.scenario import ScenarioError, load_scenario

    try:
        scenario = load_scenario(args.scenario)
    except ScenarioError as e:
        raise CliError(str(e)) from None
    if not (args.perturbation > 0 and math.isfinite(args.perturbation)):
        raise CliError("--perturbation must be > 0")
    if not (0 < args.min_perturbation <= args.perturbation):
        raise CliError("--min-perturbation must be > 0 and <= --perturbation")
    if not math.isfinite(args.section_value):
        raise CliError("--section-value must be finite")
    if not (0 < args.restart_lead <= 0.2):
        raise CliError("--restart-lead must be in (0, 0.2] s")
    if args.warmup_strides < 1:
        raise CliError("--warmup-strides must be >= 1")
    if not (args.section_delay >= 0 and math.isfinite(args.section_delay)):
        raise CliError("--section-delay must be >= 0")
    if not args.max_stride > 0:
        raise CliError("--max-stride must be > 0")
    if args.workers < 1:
        raise CliError("--workers must be >= 1")
    from diagrams.output import OutputError, prepare_output

    try:
        # The project's output folder (diagrams/output.py): refusals now, a temporary
        # sibling renamed at the end, --force only on a folder this project wrote.
        output = prepare_output(args.out, force=args.force, program="vls-stability")
    except OutputError as e:
        raise CliError(str(e)) from None
    return scenario, output


# How both sections' columns are computed (stability.json's difference_scheme).
_CLEAN_SCHEME = ("central, decision-clean per column: (P(z*+h_i e_i) - P(z*-h_i e_i)) / 2h_i, "
                 "h_i = H / 4^k with the smallest k for which both runs take the unperturbed "
                 "run's gait-state decisions (exchanges, support side, toe pivot, each foot's "
                 "heel and toe contact flags, at the same 3 ms updates)")


def _pairs(values) -> list:
    return [[float(v.real), float(v.imag)] for v in values]


def _figure(path: Path, sets: dict) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(5.5, 5.5))
    angle = np.linspace(0, 2 * np.pi, 400)
    ax.plot(np.cos(angle), np.sin(angle), color="0.4", lw=1, label="unit circle")
    for (label, values), marker in zip(sets.items(), ("o", "x")):
        ax.plot(values.real, values.imag, marker, ls="none", mfc="none", label=label)
    extent = max(1.2, 1.1 * max(float(np.abs(v).max()) for v in sets.values()))
    ax.set_xlim(-extent, extent)
    ax.set_ylim(-extent, extent)
    ax.set_aspect("equal")
    ax.axhline(0, color="0.8", lw=0.5)
    ax.axvline(0, color="0.8", lw=0.5)
    ax.set_xlabel("Re")
    ax.set_ylabel("Im")
    ax.set_title("Floquet multipliers of the stride map")
    ax.legend(loc="upper right", fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def run(args) -> int:
    scenario, output = _check(args)
    try:
        return _run(args, scenario, output)
    except BaseException:
        output.discard()
        raise


def _mapper(args, finished, poll):
    if not args.scheduler:
        return None
    from diagrams.stability import map_engine

    def mapper(function, payloads):
        return map_engine(function, payloads, scheduler=args.scheduler, finished=finished, poll=poll)
    return mapper


def _common(args, scenario) -> dict:
    from diagrams.scenario import scenario_as_dict

    return {"scenario": scenario.name,
            "perturbation_units": "the coordinate's own: m, rad, m/s, rad/s",
            "scenario_values": scenario_as_dict(scenario)}


def _write(output, result, sets) -> None:
    with output as tmp:
        (tmp / "stability.json").write_text(json.dumps(result, indent=2) + "\n")
        sets = {label: values for label, values in sets.items() if values is not None}
        if sets:
            _figure(tmp / "multipliers.png", sets)


def _interrupted(args, scenario, output, finished, wall0) -> int:
    """Ctrl-C / SIGTERM: the finished tasks' raw columns, no multipliers; or nothing."""
    from diagrams.cli import INTERRUPTED_EXIT_STATUS

    if not finished:
        raise KeyboardInterrupt  # exit_on_interrupt: one line, nothing written
    result = _common(args, scenario)
    result.update(interrupted=True, section_kind=args.section,
                  perturbation_size=args.perturbation,
                  floquet_multipliers=None, floquet_max_abs=None, stable=None,
                  note="interrupted: only the tasks listed finished; a Jacobian needs every "
                       "column, so no multipliers",
                  finished_tasks=[{k: v for k, v in o.items()} for o in finished],
                  wall_s=time.perf_counter() - wall0,
                  command=" ".join(["vls-stability"] + sys.argv[1:]))
    _write(output, result, {})
    print(f"error: interrupted; the {len(finished)} finished task(s) are written to "
          f"{output.target / 'stability.json'}", file=sys.stderr)
    return INTERRUPTED_EXIT_STATUS


def _run(args, scenario, output) -> int:
    wall0 = time.perf_counter()
    finished = []
    try:
        # A Ctrl-C (or SIGTERM) raises KeyboardInterrupt at once, and is also
        # recorded: one that Python loses (raised in a garbage-collector
        # callback) is raised by the engine's poll instead.
        with StopRequests(interrupt_at_once=True) as stop:
            if args.section == "event":
                return _run_event(args, scenario, output, finished, wall0, stop.raise_if_requested)
            return _run_delay(args, scenario, output, finished, wall0, stop.raise_if_requested)
    except KeyboardInterrupt:
        return _interrupted(args, scenario, output, finished, wall0)


def _clean_columns(args, scenario, finished, poll) -> dict:
    """The section's decision-clean columns (diagrams/stability.py), on the engine."""
    from diagrams.stability import walker_clean_columns

    print(f"vls-stability: {args.section} section, 39 decision-clean columns from H = "
          f"{args.perturbation:g} (down to {args.min_perturbation:g})"
          f"{' and at half their steps' if args.halving else ''} on {args.workers} workers "
          f"after {args.warmup_strides} strides of warm-up", file=sys.stderr, flush=True)
    return walker_clean_columns(
        scenario, section=args.section, warmup_strides=args.warmup_strides,
        max_stride_s=args.max_stride, section_delay_s=args.section_delay,
        event_value_m=args.section_value, restart_lead_s=args.restart_lead,
        size=args.perturbation, min_size=args.min_perturbation, shrink=4.0,
        halving=args.halving, workers=args.workers, mapper=_mapper(args, finished, poll),
        finished=finished, poll=poll)


def _run_event(args, scenario, output, finished, wall0, poll) -> int:
    from diagrams.stability import event_section_estimate, multiplier_change

    merged = _clean_columns(args, scenario, finished, poll)
    try:
        estimate = event_section_estimate(merged)
    except (ValueError, np.linalg.LinAlgError) as e:  # a failed run (NaN) in a column
        result = _common(args, scenario)
        result.update(section_kind="event", floquet_multipliers=None, floquet_max_abs=None,
                      stable=None, error=f"no multipliers: {e}", columns_raw=merged,
                      command=" ".join(["vls-stability"] + sys.argv[1:]))
        _write(output, result, {})
        print(f"error: no multipliers ({e}); the columns are in {output.target}",
              file=sys.stderr)
        return 1
    z_star, p_star = np.asarray(merged["z_star"]), np.asarray(merged["p_star"])
    fields = merged["section_fields"]
    records = merged["records"]
    multipliers = estimate["multipliers"]
    result = _common(args, scenario)
    result.update({
        "section_kind": "event",
        "perturbation_size": args.perturbation,
        "min_perturbation_size": args.min_perturbation,
        "difference_scheme": _CLEAN_SCHEME,
        "section": {
            "definition": merged["section"],
            "function": "base_x - support_foot_x - value [m], crossed upward",
            "value_m": fields["event_value_m"],
            "support_side": fields["support_side"],
            "interpolation": "linear in z between the plant samples around the crossing",
            "coordinates": merged["coordinates"],
            "section_time_s": merged["section_time_s"],
            "restart_time_s": merged["restart_time_s"],
            "restart_lead_s": fields["restart_lead_s"],
            "stride_end_s": merged["stride_end_s"],
            "gradient": merged["gradient"],
            "warmup_strides": args.warmup_strides,
            "reference_decisions": merged["reference_decisions"],
            "jacobian_restriction": "A (B^T DS) = B^T DE by least squares, B an orthonormal "
                                    "basis of the section's tangent space (gradient . B = 0), "
                                    "DS / DE the columns of the crossing in the run's own "
                                    "stride / one stride later",
        },
        "fixed_point": z_star.tolist(),
        "return_residual_max_abs": float(np.abs(p_star - z_star).max()),
        "columns": [{"coordinate": merged["coordinates"][r["index"]], "h": r["h"],
                     "clean": r["clean"], "tried": r["tried"],
                     **({"half_h": r["half"]["h"], "half_clean": r["half"]["clean"]}
                        if "half" in r else {})} for r in records],
        "all_columns_clean": estimate["clean"],
        "restriction_residual": estimate["residual"],
        # Of B^T DS: how well the runs' own crossings span the section (small: the pinv amplifies).
        "start_singular_values": np.asarray(estimate["start_singular_values"]).tolist(),
        "jacobian": estimate["jacobian"].tolist(),
        "jacobian_start": estimate["jacobian_start"].tolist(),
        "jacobian_end": estimate["jacobian_end"].tolist(),
        "floquet_multipliers": _pairs(multipliers),
        "floquet_max_abs": float(np.abs(multipliers).max()),
        "stable": bool(np.abs(multipliers).max() < 1.0),
        "runs": merged["runs"],
    })
    sets = {f"h_i from H = {args.perturbation:g}": multipliers}
    if args.halving:
        half = event_section_estimate(merged, half=True)
        result["half_perturbation"] = {
            "perturbation_size": "h_i / 2 per column",
            "floquet_multipliers": _pairs(half["multipliers"]),
            "floquet_max_abs": float(np.abs(half["multipliers"]).max()),
            "all_columns_clean": half["clean"],
            "restriction_residual": half["residual"],
            "jacobian": half["jacobian"].tolist(),
            "jacobian_start": half["jacobian_start"].tolist(),
            "jacobian_end": half["jacobian_end"].tolist()}
        # Per column: how much its two parts change from h_i to h_i / 2.
        for i, column in enumerate(result["columns"]):
            column["end_change_at_half"] = float(np.abs(
                estimate["jacobian_end"][:, i] - half["jacobian_end"][:, i]).max())
            column["start_change_at_half"] = float(np.abs(
                estimate["jacobian_start"][:, i] - half["jacobian_start"][:, i]).max())
        result["multiplier_change_at_half_perturbation"] = multiplier_change(
            multipliers, half["multipliers"])
        sets["h_i / 2"] = half["multipliers"]
    result["wall_s"] = time.perf_counter() - wall0
    result["workers"] = args.workers
    result["command"] = " ".join(["vls-stability"] + sys.argv[1:])
    _write(output, result, sets)
    unclean = [c["coordinate"] for c in result["columns"] if not c["clean"]]
    text = (f"max |multiplier| {result['floquet_max_abs']:.3f} (event section, "
            f"{len(records) - len(unclean)}/{len(records)} columns clean)")
    if "multiplier_change_at_half_perturbation" in result:
        text += f"; change at h/2: {result['multiplier_change_at_half_perturbation']:.3g}"
    print(f"{text}; wall {result['wall_s']:.0f} s -> {output.target}")
    return 0


def _run_delay(args, scenario, output, finished, wall0, poll) -> int:
    from diagrams.stability import delay_section_estimate, multiplier_change

    merged = _clean_columns(args, scenario, finished, poll)
    z_star, p_star = np.asarray(merged["z_star"]), np.asarray(merged["p_star"])
    records = merged["records"]
    result = _common(args, scenario)
    result.update({
        "section_kind": "delay",
        "perturbation_size": args.perturbation,
        "min_perturbation_size": args.min_perturbation,
        "difference_scheme": _CLEAN_SCHEME,
        "section": {
            "definition": merged["section"],
            "coordinates": merged["coordinates"],
            "section_time_s": merged["section_time_s"],
            "stride_end_s": merged["stride_end_s"],
            "warmup_strides": args.warmup_strides,
            "delay_after_exchange_s": merged["section_delay_s"],
            "reference_decisions": merged["reference_decisions"],
        },
        "fixed_point": z_star.tolist(),
        "return_residual_max_abs": float(np.abs(p_star - z_star).max()),
        "columns": [{"coordinate": merged["coordinates"][r["index"]], "h": r["h"],
                     "clean": r["clean"], "tried": r["tried"],
                     **({"half_h": r["half"]["h"], "half_clean": r["half"]["clean"]}
                        if "half" in r else {})} for r in records],
        "runs": merged["runs"],
    })
    try:
        estimates = [delay_section_estimate(merged)]
        if args.halving:
            estimates.append(delay_section_estimate(merged, half=True))
    except (ValueError, np.linalg.LinAlgError) as e:  # a failed run (NaN) in a column
        result.update(floquet_multipliers=None, floquet_max_abs=None, stable=None,
                      error=f"no multipliers: {e}", columns_raw=merged,
                      command=" ".join(["vls-stability"] + sys.argv[1:]))
        _write(output, result, {})
        print(f"error: no multipliers ({e}); the columns are in {output.target}",
              file=sys.stderr)
        return 1
    first = estimates[0]
    multipliers = first["multipliers"]
    result.update({
        "all_columns_clean": first["clean"],
        "jacobian": first["jacobian"].tolist(),
        "floquet_multipliers": _pairs(multipliers),
        "floquet_max_abs": float(np.abs(multipliers).max()),
        "stable": bool(np.abs(multipliers).max() < 1.0),
    })
    sets = {f"h_i from H = {args.perturbation:g}": multipliers}
    if args.halving:
        half = estimates[1]
        result["half_perturbation"] = {
            "perturbation_size": "h_i / 2 per column",
            "floquet_multipliers": _pairs(half["multipliers"]),
            "floquet_max_abs": float(np.abs(half["multipliers"]).max()),
            "all_columns_clean": half["clean"],
            "jacobian": half["jacobian"].tolist()}
        for i, column in enumerate(result["columns"]):
            column["change_at_half"] = float(np.abs(
                first["jacobian"][:, i] - half["jacobian"][:, i]).max())
        result["multiplier_change_at_half_perturbation"] = multiplier_change(
            multipliers, half["multipliers"])
        sets["h_i / 2"] = half["multipliers"]
    result["wall_s"] = time.perf_counter() - wall0
    result["workers"] = args.workers
    result["command"] = " ".join(["vls-stability"] + sys.argv[1:])
    _write(output, result, sets)
    unclean = [c["coordinate"] for c in result["columns"] if not c["clean"]]
    text = (f"max |multiplier| {result['floquet_max_abs']:.3f} (delay section, "
            f"{len(records) - len(unclean)}/{len(records)} columns clean)")
    if "multiplier_change_at_half_perturbation" in result:
        text += f"; change at h/2: {result['multiplier_change_at_half_perturbation']:.3g}"
    print(f"{text}; wall {result['wall_s']:.0f} s -> {output.target}")
    return 0


@exit_on_interrupt
def main(argv=None) -> int:
    args = _parse(argv)
    try:
        return run(args)
    except CliError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
