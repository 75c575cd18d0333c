"""Benchmark of the DRM library (not a test; numbers depend on the machine).

Measures, in one run:
  1. the paper's 4-link sweep (link-2 DRM + RM + link DM, hand task (x, y)) at
     --resolution deg: systems.drm.evaluate batched over all configurations
     against a plain Python loop calling it once per configuration, on the
     same Drake-computed matrices; plus the cost of getting those matrices
     from Drake (CalcMassMatrix + Jacobians, one configuration at a time);
  2. one humanoid-sized evaluation: a 20-DOF planar serial chain built with
     models.fourlink.add_planar_arm (20 links, 17 intermediate links and the
     hand), Drake matrices + evaluate, per state; and the batched rate of
     evaluate on a stack of such states.

Usage:  python benchmarks/bench_drm.py [--resolution 1] [--repeats 3] [--json PATH]
"""

from __future__ import annotations

import argparse
import json
import platform
import sys
import time
from pathlib import Path

import numpy as np

from models.fourlink import FourLinkParams, add_planar_arm, link_tip_frames, paper_configuration
from systems import drm
from systems.drm_drake import DrmEvaluator, LinkPoint


def _best_time(fn, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def _evaluator(num_links: int, params: FourLinkParams, link_numbers):
    from pydrake.multibody.plant import MultibodyPlant

    plant = MultibodyPlant(time_step=0.0)
    model = add_planar_arm(plant, params, num_links)
    plant.Finalize()
    context = plant.CreateDefaultContext()
    tips = link_tip_frames(plant, model, params, num_links)
    evaluator = DrmEvaluator(
        plant,
        task=LinkPoint(*tips[-1], name="hand"),
        links=[LinkPoint(*tips[k - 1], name=f"link{k}") for k in link_numbers],
        rows=("x", "y"),
    )
    return plant, context, evaluator


def bench_fourlink(resolution_deg: float, repeats: int) -> dict:
    from diagrams.fourlink_cli import grid_angles_deg

    plant, context, evaluator = _evaluator(4, FourLinkParams(), [2])
    angles = np.deg2rad(grid_angles_deg(resolution_deg))
    q2, q4 = np.meshgrid(angles, angles, indexing="ij")
    positions = paper_configuration(q2, q4).reshape(-1, 4)
    count = positions.shape[0]

    t0 = time.perf_counter()
    mats = evaluator.CalcMatricesAtPositions(context, positions)
    drake_time = time.perf_counter() - t0

    batched = _best_time(lambda: drm.evaluate(mats.M, mats.J_task, mats.J_links), repeats)

    def loop():
        for k in range(count):
            drm.evaluate(mats.M[k], mats.J_task[k], mats.J_links[k])

    looped = _best_time(loop, 1)
    # the two agree (same numbers, not only the same speed class)
    b = drm.evaluate(mats.M, mats.J_task, mats.J_links).drm.measure
    spot = np.linspace(0, count - 1, 50).astype(int)
    worst = max(abs(float(drm.evaluate(mats.M[k], mats.J_task[k], mats.J_links[k]).drm.measure[0]) - b[k, 0]) / b[k, 0] for k in spot)
    return {
        "resolution_deg": resolution_deg,
        "configurations": count,
        "drake_matrices_s": drake_time,
        "batched_s": batched,
        "looped_s": looped,
        "batched_evals_per_s": count / batched,
        "looped_evals_per_s": count / looped,
        "speedup": looped / batched,
        "drake_matrices_per_s": count / drake_time,
        "end_to_end_batched_evals_per_s": count / (drake_time + batched),
        "max_rel_diff_batched_vs_looped": worst,
    }


def bench_humanoid_sized(repeats: int, states: int = 200, batch: int = 2000) -> dict:
    n = 20
    params = FourLinkParams(length=0.085, mass=3.2)  # about 1.7 m and 64 kg in total
    intermediate = list(range(2, 19))  # 17 intermediate links
    plant, context, evaluator = _evaluator(n, params, intermediate)
    rng = np.random.default_rng(0)
    Q = rng.uniform(-1.0, 1.0, (states, n))

    def drake_only():
        for q in Q:
            plant.SetPositions(context, q)
            evaluator.CalcMatrices(context)

    def full():
        for q in Q:
            plant.SetPositions(context, q)
            evaluator.Calc(context)

    mats = evaluator.CalcMatricesAtPositions(context, Q)

    def numpy_only():
        for k in range(states):
            drm.evaluate(mats.M[k], mats.J_task[k], mats.J_links[k])

    drake_t = _best_time(drake_only, repeats) / states
    numpy_t = _best_time(numpy_only, repeats) / states
    full_t = _best_time(full, repeats) / states

    # batched: a stack of states (random SPD M and random Jacobians of the same size)
    A = rng.normal(size=(batch, n, n))
    M = A @ np.swapaxes(A, 1, 2) + n * np.eye(n)
    J_task = rng.normal(size=(batch, 2, n))
    J_links = rng.normal(size=(batch, len(intermediate), 2, n))
    batched_t = _best_time(lambda: drm.evaluate(M, J_task, J_links), repeats) / batch
    return {
        "dof": n,
        "intermediate_links": len(intermediate),
        "drake_matrices_ms": 1e3 * drake_t,
        "evaluate_ms": 1e3 * numpy_t,
        "one_evaluation_ms": 1e3 * full_t,
        "batched_evaluate_ms_per_state": 1e3 * batched_t,
        "batch": batch,
    }


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--resolution", type=float, default=1.0, help="4-link grid step [deg] (default 1: 32041 configurations)")
    parser.add_argument("--repeats", type=int, default=3, help="best of N for the timed sections")
    parser.add_argument("--json", type=Path, default=None, help="also write the results to this JSON file")
    args = parser.parse_args(argv)
    if args.repeats < 1:
        print("error: --repeats must be >= 1", file=sys.stderr)
        return 2

    four = bench_fourlink(args.resolution, args.repeats)
    hum = bench_humanoid_sized(args.repeats)
    rows = [
        ("4-link sweep configurations", f"{four['configurations']}", ""),
        ("  Drake M + J (per-config loop)", f"{four['drake_matrices_per_s']:.0f}", "configs/s"),
        ("  drm.evaluate batched", f"{four['batched_evals_per_s']:.0f}", "evals/s"),
        ("  drm.evaluate per-config loop", f"{four['looped_evals_per_s']:.0f}", "evals/s"),
        ("  batched / looped", f"{four['speedup']:.1f}", "x"),
        ("  end to end (Drake + batched)", f"{four['end_to_end_batched_evals_per_s']:.0f}", "evals/s"),
        ("  max rel. diff batched vs looped", f"{four['max_rel_diff_batched_vs_looped']:.1e}", ""),
        (f"humanoid-sized ({hum['dof']} DOF, {hum['intermediate_links']} links)", "", ""),
        ("  Drake M + 18 Jacobians", f"{hum['drake_matrices_ms']:.3f}", "ms/state"),
        ("  drm.evaluate (one state)", f"{hum['evaluate_ms']:.3f}", "ms/state"),
        ("  one full evaluation", f"{hum['one_evaluation_ms']:.3f}", "ms/state"),
        (f"  drm.evaluate batched ({hum['batch']})", f"{hum['batched_evaluate_ms_per_state']:.3f}", "ms/state"),
    ]
    width = max(len(r[0]) for r in rows)
    print(f"bench_drm  (python {platform.python_version()}, numpy {np.__version__}, {platform.machine()})")
    for name, value, unit in rows:
        print(f"{name:<{width}}  {value:>10}  {unit}")
    if args.json is not None:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps({"fourlink": four, "humanoid_sized": hum}, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
