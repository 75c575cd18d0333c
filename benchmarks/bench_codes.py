"""Per-call cost of two or more versions of the code, interleaved in one process.

    python benchmarks/bench_codes.py DIR [DIR ...] [--rounds 7] [--states 300]
    git archive 3361314 | tar -x -C /tmp/old && python benchmarks/bench_codes.py /tmp/old .

Each DIR is a tree of this project (a worktree or a ``git archive`` of a
commit). Its ``systems``, ``models`` and ``diagrams`` packages are imported
in turn into this one process (pydrake and numpy are shared), so every
version is timed under the same load, in rounds that alternate between the
versions; the fastest round of each counts. Measured, as CPU time per call
(process_time):

1. one humanoid DRM evaluation (``HumanoidDrmEvaluator.Evaluate``, what the
   DRM monitor does at every sample) on ``--states`` states logged along a
   0.6 s walk of the default scenario (both support sides, flat and on the
   toe), each version on its own plant;
2. one VLS controller update (``EvalUniquePeriodicDiscreteUpdate`` of the
   controller after the plant state is set, so its ``X_HR`` and
   ``gait_report`` inputs and its plant-context cache entry are recomputed,
   as after a plant step) at 28 states of the default walk (monitor off),
   each version in its own walking diagram.

It prints each version's figures and their ratios to the first DIR's, and
checks that the last two versions compute the same controller updates and
DRM values (the largest relative difference of DRMSI and of drm_vector, and
whether the ranks are equal). A version whose API differs (an older
evaluator that needs its SupportRootedDynamics passed) is handled; one
without the walking diagram is reported and skipped for part 2.
"""

import argparse
import importlib
import sys
import time
from pathlib import Path

import numpy as np

PACKAGES = ("systems", "models", "diagrams")


class _Tree:
    """``with _Tree(root):`` imports this project's packages from ``root`` (and only there).

    On entry the packages of any other tree are forgotten (their modules stay
    alive in the objects made from them) and ``root`` goes first on sys.path;
    on exit it is removed again. Build everything of one version inside it
    (imports done at call time then also resolve to that tree).
    """

    def __init__(self, root: str):
        self.root = root

    def __enter__(self):
        for name in list(sys.modules):
            if name.split(".")[0] in PACKAGES:
                del sys.modules[name]
        sys.path.insert(0, self.root)
        return self

    def __exit__(self, *exc):
        sys.path.remove(self.root)
        return False


class _Version:
    """One tree's evaluator (on its own plant) and walking diagram, imported once."""

    def __init__(self, root: str):
        self.root = root
        with _Tree(root):
            self._build()

    def _build(self):
        from pydrake.multibody.plant import MultibodyPlant
        from pydrake.systems.analysis import Simulator

        humanoid_module = importlib.import_module("models.humanoid")
        monitor_module = importlib.import_module("systems.drm_monitor")
        chain_module = importlib.import_module("systems.support_rooted")
        scenario_module = importlib.import_module("diagrams.scenario")
        walking_module = importlib.import_module("diagrams.walking")
        for module in (humanoid_module, monitor_module, chain_module, walking_module):
            if not module.__file__.startswith(self.root):
                raise RuntimeError(f"{module.__name__} came from {module.__file__}, not {self.root}")
        self.plant = MultibodyPlant(1e-3)
        humanoid = humanoid_module.add_humanoid(self.plant)
        self.plant.Finalize()
        self.evaluator = monitor_module.HumanoidDrmEvaluator(
            self.plant, humanoid, chain_module.SupportRootedDynamics(self.plant, humanoid))
        self.context = self.plant.CreateDefaultContext()
        scenario = scenario_module.load_scenario("default")
        scenario.drm_monitor.enabled = False
        diagram, self.handles = walking_module.build_walking_diagram(scenario)
        self.simulator = Simulator(diagram)
        self.root_context = self.simulator.get_mutable_context()
        self.handles.set_initial_state(self.root_context)
        self.simulator.Initialize()
        self.walk_states = []

    def record_walk_states(self, times) -> None:
        plant = self.handles.plant
        plant_context = plant.GetMyMutableContextFromRoot(self.root_context)
        for t in times:
            self.simulator.AdvanceTo(t)
            self.walk_states.append(plant.GetPositionsAndVelocities(plant_context).copy())

    def time_evaluations(self, cases):
        """(CPU s per evaluation, samples)."""
        plant, context, evaluator = self.plant, self.context, self.evaluator
        total, samples = 0.0, []
        for x, side, toe in cases:
            plant.SetPositionsAndVelocities(context, x)
            start = time.process_time()
            sample = evaluator.Evaluate(context, side, toe)
            total += time.process_time() - start
            samples.append(sample)
        return total / len(cases), samples

    def time_controller_updates(self):
        """(CPU s per update, the updated discrete state of each)."""
        plant, controller = self.handles.plant, self.handles.controller
        plant_context = plant.GetMyMutableContextFromRoot(self.root_context)
        controller_context = controller.GetMyContextFromRoot(self.root_context)
        total, updates = 0.0, []
        for x in self.walk_states:
            plant.SetPositionsAndVelocities(plant_context, x)
            start = time.process_time()
            update = controller.EvalUniquePeriodicDiscreteUpdate(controller_context)
            total += time.process_time() - start
            updates.append(np.concatenate([update.get_vector(k).CopyToVector()
                                           for k in range(update.num_groups())]))
        return total / len(self.walk_states), updates


def _logged_cases(root: str, count: int):
    """(x, support side, toe pivot) at `count` states of a 0.6 s default walk (the tree's own code)."""
    with _Tree(root):
        scenario = importlib.import_module("diagrams.scenario").load_scenario("default")
        result = importlib.import_module("diagrams.simulate").simulate_walk(scenario, 0.6)
    x, gait = result.data["state"], result.data["gait_vector"]
    picks = np.linspace(0, len(x) - 1, count).astype(int)
    return [(x[k], "left" if gait[k][1] > 0.5 else "right", bool(gait[k][4] > 0.5)) for k in picks]


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("roots", nargs="+", help="trees of this project (the first is the reference)")
    parser.add_argument("--rounds", type=int, default=7, help="alternating rounds; the fastest counts")
    parser.add_argument("--states", type=int, default=300, help="logged states evaluated per round")
    args = parser.parse_args(argv)
    for root in args.roots:
        if not (Path(root) / "systems" / "drm_monitor.py").is_file():
            parser.error(f"{root} is not a tree of this project (no systems/drm_monitor.py)")
    if args.rounds < 1 or args.states < 1:
        parser.error("--rounds and --states must be at least 1")
    roots = [str(Path(root).resolve()) for root in args.roots]
    versions = [_Version(root) for root in roots]
    cases = _logged_cases(roots[-1], args.states)
    times = np.arange(0.15, 1.5 + 1e-9, 0.05)
    for version in versions:
        with _Tree(version.root):
            version.record_walk_states(times)
    best_eval = [np.inf] * len(versions)
    best_update = [np.inf] * len(versions)
    samples, updates = [None] * len(versions), [None] * len(versions)
    for _ in range(args.rounds):
        for i, version in enumerate(versions):
            with _Tree(version.root):
                per_eval, samples[i] = version.time_evaluations(cases)
                per_update, updates[i] = version.time_controller_updates()
            best_eval[i] = min(best_eval[i], per_eval)
            best_update[i] = min(best_update[i], per_update)
    print(f"CPU time per call, fastest of {args.rounds} alternating rounds "
          f"({len(cases)} DRM states, {len(times)} controller states):")
    for i, version in enumerate(versions):
        print(f"  {version.root}: DRM evaluation {1e3 * best_eval[i]:.3f} ms "
              f"({best_eval[i] / best_eval[0]:.3f} of the first), controller update "
              f"{1e6 * best_update[i]:.0f} us ({best_update[i] / best_update[0]:.3f})")
    if len(versions) >= 2:
        same_walk = all(np.array_equal(p, q) for p, q in zip(versions[-2].walk_states,
                                                             versions[-1].walk_states))
        a, b = samples[-2], samples[-1]
        drmsi = max(abs(p.drmsi - q.drmsi) / max(abs(p.drmsi), 1e-300) for p, q in zip(a, b))
        vector = max(float(np.max(np.abs(p.vector() - q.vector())
                                  / np.maximum(np.abs(p.vector()), 1e-300))) for p, q in zip(a, b))
        ranks = all(np.array_equal(p.drm_rank, q.drm_rank) and np.array_equal(p.rm_rank, q.rm_rank)
                    for p, q in zip(a, b))
        print(f"last two versions: DRMSI largest relative difference {drmsi:.1e}, drm_vector "
              f"{vector:.1e}, ranks equal: {ranks}; controller updates bit-identical: "
              f"{same_walk and all(np.array_equal(p, q) for p, q in zip(updates[-2], updates[-1]))}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
