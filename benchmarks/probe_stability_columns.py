"""Why vls-stability's multipliers do not converge: Jacobian columns over perturbation sizes.

The study of docs/stability.md ("Convergence"): for a few section coordinates,
the central-difference column (P(z* + h e_i) - P(z* - h e_i)) / 2h of the
walker's stride map at sizes h over more than two decades, with, for each
perturbed stride, how far its closing exchange (t1) moved, in gait-state
updates (3 ms). One process, serial (a warm-up of 10 strides, then 2 runs
per size and coordinate, ~3 CPU-s each):

    python benchmarks/probe_stability_columns.py [--scenario default] [--coordinates a,b,...]
        [--sizes 0.02,0.01,...] [--section delay|event] [--warmup-strides N] [--out probe.json]

With ``--section event`` (docs/stability.md) each run gives the crossing of its
own stride z_s and of the next z_e; the column printed is z_e's, with z_s's
norm, whether each perturbed run took the unperturbed run's gait-state
decisions ("same decisions"), and the second difference of z_e.
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

DEFAULT_COORDINATES = "neck_q,right_knee_q,support_foot_vx"
DEFAULT_SIZES = "0.02,0.01,0.005,0.0025,0.00125,0.000625,0.0003125,0.0001"


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--scenario", default="default")
    p.add_argument("--coordinates", default=DEFAULT_COORDINATES)
    p.add_argument("--sizes", default=DEFAULT_SIZES)
    p.add_argument("--warmup-strides", type=int, default=10)
    p.add_argument("--section", choices=("delay", "event"), default="delay")
    p.add_argument("--out", default="")
    args = p.parse_args()

    from diagrams.cli import quiet_drake_notices
    from diagrams.scenario import load_scenario
    from diagrams.stability import WalkerStrideMap

    quiet_drake_notices()
    wall0 = time.perf_counter()
    stride_map = WalkerStrideMap(load_scenario(args.scenario), warmup_strides=args.warmup_strides,
                                 section=args.section)
    coordinates = list(stride_map.section.coordinates)
    period = stride_map.period
    n = stride_map.dimension
    event = args.section == "event"

    def run(delta):
        z = stride_map.run_from_section(delta)
        last = dict(stride_map.last_run)
        return z, last.get("t1_close", np.nan), last.get("decisions")

    z0, t0, d0 = run(np.zeros(n))
    # The same run twice: the map is deterministic from the snapshot.
    z0b, t0b, _ = run(np.zeros(n))
    end = slice(n, 2 * n) if event else slice(0, n)
    report = {"scenario": args.scenario, "section": args.section,
              "section_time_s": stride_map.section_time, "closing_exchange_s": t0,
              "repeat_identical": bool(np.array_equal(z0, z0b) and t0 == t0b),
              "return_residual": float(np.max(np.abs(z0[end] - stride_map.z_star))),
              "columns": {}}
    print(f"section {stride_map.section_time:.3f} s, closing exchange {t0:.4f} s, "
          f"repeat identical {report['repeat_identical']}, residual {report['return_residual']:.3g}")
    for name in args.coordinates.split(","):
        i = coordinates.index(name)
        rows = []
        for h in [float(s) for s in args.sizes.split(",")]:
            delta = np.zeros(n)
            delta[i] = h
            zp, tp, dp = run(delta)
            zm, tm, dm = run(-delta)
            column = (zp[end] - zm[end]) / (2 * h)
            rows.append({"h": h, "column": column.tolist(),
                         "column_norm": float(np.linalg.norm(column)),
                         "column_max_abs": float(np.max(np.abs(column))),
                         "shift_plus_updates": round((tp - t0) / period),
                         "shift_minus_updates": round((tm - t0) / period),
                         "same_decisions": [dp == d0, dm == d0] if event else None,
                         "start_column_norm": float(np.linalg.norm((zp[:n] - zm[:n]) / (2 * h)))
                         if event else None,
                         "second_difference": float(np.max(np.abs(zp[end] + zm[end] - 2 * z0[end]))),
                         "one_sided_asymmetry": float(np.linalg.norm((zp[end] - z0[end]) / h
                                                                     + (zm[end] - z0[end]) / h))})
            r = rows[-1]
            same = (f" same decisions {r['same_decisions']}" if event else "")
            print(f"{name:>16} h={h:<10g} |col|={r['column_norm']:9.4f} max={r['column_max_abs']:9.4f} "
                  f"exchange shift +h {r['shift_plus_updates']:+d}, -h {r['shift_minus_updates']:+d} "
                  f"updates;{same} 2nd diff {r['second_difference']:.3g}", flush=True)
        # Change of the column between successive sizes.
        for a, b in zip(rows[:-1], rows[1:]):
            b["change_from_previous"] = float(np.max(np.abs(np.array(a["column"]) - np.array(b["column"]))))
        report["columns"][name] = rows
    report["wall_s"] = time.perf_counter() - wall0
    print(f"wall {report['wall_s']:.0f} s")
    if args.out:
        with open(args.out, "w") as f:
            json.dump(report, f, indent=1)


if __name__ == "__main__":
    main()
