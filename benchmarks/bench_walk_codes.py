"""The whole walking diagram of two or more versions of the code, interleaved in one process.

    python benchmarks/bench_walk_codes.py DIR [DIR ...] [--duration 4] [--chunk 0.25]
                                          [--scenario default]
    git archive main | tar -x -C /tmp/main && python benchmarks/bench_walk_codes.py /tmp/main .

Each DIR is a tree of this project (a worktree or a ``git archive`` of a
commit), imported into this one process as ``bench_codes.py`` does (its
``systems``, ``models`` and ``diagrams`` packages in turn; pydrake and numpy
shared). Every version builds the scenario's walking diagram (DRM monitor
off, fall monitor on, as ``bench_walk.py`` times it) and the versions
advance in turns of ``--chunk`` simulated seconds (the order rotating from
turn to turn), each turn timed (wall and CPU time), so that all of them run
under the same drift of this shared machine's speed; ``bench_walk.py``'s
ratio of one version compared with another's, measured in separate runs,
moves by more than a few per cent between runs.

Prints each version's total wall and CPU time, their ratios to the first
DIR's, the median of the per-turn CPU ratios, and whether the versions'
walks are the same (the plant state at the end, bit for bit).
"""

import argparse
import importlib
import sys
import time
from pathlib import Path

import numpy as np

from bench_codes import _Tree


class _Walk:
    """One tree's walking diagram and simulator, advanced in timed turns."""

    def __init__(self, root: str, scenario_name: str):
        self.root = root
        with _Tree(root):
            from pydrake.systems.analysis import Simulator

            scenario = importlib.import_module("diagrams.scenario").load_scenario(scenario_name)
            walking = importlib.import_module("diagrams.walking")
            if not walking.__file__.startswith(root):
                raise RuntimeError(f"diagrams.walking came from {walking.__file__}, not {root}")
            scenario.drm_monitor.enabled = False
            diagram, self.handles = walking.build_walking_diagram(scenario)
            self.simulator = Simulator(diagram)
            self.context = self.simulator.get_mutable_context()
            self.handles.set_initial_state(self.context)
            self.simulator.set_monitor(walking.FallMonitor(diagram, self.handles, self.context,
                                                           scenario.fall))
            self.simulator.Initialize()
        self.wall = 0.0
        self.cpu = 0.0
        self.turn_cpu = []

    def advance_to(self, t: float) -> None:
        with _Tree(self.root):
            start, start_cpu = time.perf_counter(), time.process_time()
            self.simulator.AdvanceTo(t)
            cpu = time.process_time() - start_cpu
            self.wall += time.perf_counter() - start
        self.cpu += cpu
        self.turn_cpu.append(cpu)

    def final_state(self) -> np.ndarray:
        plant = self.handles.plant
        return plant.GetPositionsAndVelocities(plant.GetMyContextFromRoot(self.context)).copy()


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("roots", nargs="+", help="trees of this project (the first is the reference)")
    parser.add_argument("--duration", type=float, default=4.0, help="simulated seconds per version")
    parser.add_argument("--chunk", type=float, default=0.25, help="simulated seconds per turn")
    parser.add_argument("--scenario", default="default")
    args = parser.parse_args(argv)
    for root in args.roots:
        if not (Path(root) / "diagrams" / "walking.py").is_file():
            parser.error(f"{root} is not a tree of this project (no diagrams/walking.py)")
    if args.duration <= 0 or args.chunk <= 0:
        parser.error("--duration and --chunk must be positive")
    roots = [str(Path(root).resolve()) for root in args.roots]
    walks = [_Walk(root, args.scenario) for root in roots]
    turns = int(np.ceil(args.duration / args.chunk - 1e-9))
    for k in range(turns):
        t = min(args.duration, (k + 1) * args.chunk)
        for i in range(len(walks)):
            walks[(i + k) % len(walks)].advance_to(t)
    reference = walks[0]
    print(f"scenario {args.scenario} (DRM monitor off), {args.duration:g} s simulated per version, "
          f"{turns} interleaved turns of {args.chunk:g} s:")
    for walk in walks:
        per_turn = np.array(walk.turn_cpu) / np.array(reference.turn_cpu)
        print(f"  {walk.root}: wall {walk.wall:7.2f} s ({walk.wall / reference.wall:.3f} of the first), "
              f"CPU {walk.cpu:7.2f} s ({walk.cpu / reference.cpu:.3f}; per turn median "
              f"{np.median(per_turn):.3f}, {per_turn.min():.3f} .. {per_turn.max():.3f})")
    same = all(np.array_equal(walk.final_state(), reference.final_state()) for walk in walks)
    print(f"the same walk (final plant state bit for bit): {same}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
