"""Benchmark: the DRM monitor's cost per evaluation, and the walk with the
monitor sampling every 3 ms against the same walk without it, in one run.

    python benchmarks/bench_monitor.py [--scenario default] [--duration 3] [--evaluations 300]
                                       [--repeats 2] [--chunk 0.25]

Prints (and with --json PATH writes) the wall time per monitor evaluation
(support-rooted chain + DRM/RM of every intermediate point), split into its
parts, and the real-time factor of the walking diagram without and with the
monitor, with the ratio of their wall times and of their CPU times (process
time: less moved by other processes on a shared machine). The two walks
advance in interleaved turns of ``--chunk`` simulated seconds (the order
alternating from turn to turn; bench_walk.py's way), so that the shared
machine's drift, which moves one walk's time by tens of per cent within a
minute, hits both alike; ``--repeats`` such pairs, each ratio printed, the
median counts. Targets: issue 5, the monitor no more than doubles the walk's
cost; issue 12, wall(with) / wall(without) <= 1.35.
"""

import argparse
import json
import sys
import time

import numpy as np


def _walking_simulator(scenario, monitor: bool):
    """(simulator, handles, root context) of the scenario's walking diagram, initialized."""
    from pydrake.systems.analysis import Simulator

    from diagrams.walking import build_walking_diagram

    scenario.drm_monitor.enabled = monitor
    diagram, handles = build_walking_diagram(scenario)
    simulator = Simulator(diagram)
    root = simulator.get_mutable_context()
    handles.set_initial_state(root)
    simulator.Initialize()
    return simulator, handles, root


def _interleaved_pair(scenario_name: str, duration_s: float, chunk_s: float):
    """(without, with) _TimedSimulator of one pair of walks advanced in alternating turns, and
    the with-monitor walk's (handles, root)."""
    from bench_walk import _TimedSimulator

    from diagrams.scenario import load_scenario

    without = _TimedSimulator("without", _walking_simulator(load_scenario(scenario_name), False)[0])
    simulator, handles, root = _walking_simulator(load_scenario(scenario_name), True)
    with_monitor = _TimedSimulator("with", simulator)
    order = [without, with_monitor]
    k = 0
    while without.time() < duration_s - 1e-12:
        target = min((k + 1) * chunk_s, duration_s)
        for timed in order:
            timed.advance_to(target)
        order.reverse()
        k += 1
    return without, with_monitor, handles, root


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--scenario", default="default")
    parser.add_argument("--duration", type=float, default=3.0, help="simulated seconds per walk")
    parser.add_argument("--evaluations", type=int, default=300, help="monitor evaluations timed")
    parser.add_argument("--repeats", type=int, default=2,
                        help="interleaved pairs of walks; each ratio printed, the median counts (default 2)")
    parser.add_argument("--chunk", type=float, default=0.25,
                        help="simulated seconds per turn of the interleaved walks (default 0.25)")
    parser.add_argument("--json", default=None, help="also write the numbers to this JSON file")
    args = parser.parse_args(argv)

    if args.chunk <= 0:
        parser.error("--chunk must be positive")
    # Walks: without and with the monitor (same scenario, same duration), in
    # interleaved turns; each pair's ratio, the median counts.
    pairs = [_interleaved_pair(args.scenario, args.duration, args.chunk)
             for _ in range(max(1, args.repeats))]
    walls_without = [p[0].wall for p in pairs]
    walls_with = [p[1].wall for p in pairs]
    cpus_without = [p[0].cpu for p in pairs]
    cpus_with = [p[1].cpu for p in pairs]
    wall_ratios = [w / wo for w, wo in zip(walls_with, walls_without)]
    cpu_ratios = [c / co for c, co in zip(cpus_with, cpus_without)]
    wall_without, wall_with = float(np.median(walls_without)), float(np.median(walls_with))
    handles, root = pairs[-1][2], pairs[-1][3]
    monitor = handles.extras["drm_monitor"]
    samples = int(round(args.duration / monitor.params.period_s)) + 1

    # Per evaluation, on states logged along the walk (both support cases).
    plant, humanoid = handles.plant, handles.humanoid
    state_log = handles.loggers["state"].FindLog(root)
    gait_log = handles.loggers["gait_vector"].FindLog(root)
    x = state_log.data().T
    gait = gait_log.data().T
    k_gait = np.clip(np.searchsorted(gait_log.sample_times(), state_log.sample_times(), side="right") - 1,
                     0, len(gait) - 1)
    picks = np.linspace(0, len(x) - 1, args.evaluations).astype(int)
    context = plant.CreateDefaultContext()
    evaluator = monitor.evaluator
    support_rooted = evaluator.support_rooted
    cases = []
    for k in picks:
        g = gait[k_gait[k]]
        cases.append((x[k], "left" if g[1] > 0.5 else "right", bool(g[4] > 0.5)))

    def timed(fn) -> float:
        start = time.perf_counter()
        for state, side, toe in cases:
            plant.SetPositionsAndVelocities(context, humanoid.model_instance, state)
            fn(side, toe)
        return (time.perf_counter() - start) / len(cases)

    per_eval = timed(lambda side, toe: evaluator.Evaluate(context, side, toe))
    per_chain = timed(lambda side, toe: support_rooted.Calc(context, side, toe))
    per_matrices = timed(lambda side, toe: evaluator.CalcMatrices(context, side, toe))
    per_set = timed(lambda side, toe: None)

    result = {
        "scenario": args.scenario,
        "simulated_s": args.duration,
        "monitor_period_s": monitor.params.period_s,
        "monitor_samples_per_walk": samples,
        "walls_without_monitor_s": walls_without,
        "walls_with_monitor_s": walls_with,
        "wall_without_monitor_s": wall_without,
        "wall_with_monitor_s": wall_with,
        "realtime_factor_without": args.duration / wall_without,
        "realtime_factor_with": args.duration / wall_with,
        "cost_ratios_with_over_without": wall_ratios,
        "cost_ratio_with_over_without": float(np.median(wall_ratios)),
        "cpus_without_monitor_s": cpus_without,
        "cpus_with_monitor_s": cpus_with,
        "cpu_ratios_with_over_without": cpu_ratios,
        "cpu_ratio_with_over_without": float(np.median(cpu_ratios)),
        "monitor_evaluation_ms": 1e3 * (per_eval - per_set),
        "support_rooted_chain_ms": 1e3 * (per_chain - per_set),
        "chain_plus_jacobians_ms": 1e3 * (per_matrices - per_set),
        "monitor_share_of_walk_estimate": samples * (per_eval - per_set) / wall_with,
    }
    print(f"walk, {args.duration:g} s of '{args.scenario}':")
    print(f"  without monitor: wall {wall_without:6.2f} s  real-time factor {result['realtime_factor_without']:.3f}")
    print(f"  with monitor   : wall {wall_with:6.2f} s  real-time factor {result['realtime_factor_with']:.3f}"
          f"  (every {1e3 * monitor.params.period_s:g} ms, {samples} samples)")
    print(f"  cost ratio with / without: {result['cost_ratio_with_over_without']:.2f} median of "
          f"{', '.join(f'{r:.2f}' for r in wall_ratios)} (issue 12 target <= 1.35); CPU time "
          f"{result['cpu_ratio_with_over_without']:.2f} ({', '.join(f'{r:.2f}' for r in cpu_ratios)}); "
          f"interleaved in turns of {args.chunk:g} s")
    print(f"monitor evaluation: {result['monitor_evaluation_ms']:.3f} ms "
          f"(support-rooted chain {result['support_rooted_chain_ms']:.3f} ms, "
          f"chain + Jacobians {result['chain_plus_jacobians_ms']:.3f} ms, "
          f"over {len(cases)} logged states)")
    if args.json:
        with open(args.json, "w") as f:
            json.dump(result, f, indent=2)
            f.write("\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
