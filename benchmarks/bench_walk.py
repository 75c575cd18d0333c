"""Real-time factor of the walking diagram against the same plant stepping alone.

    python benchmarks/bench_walk.py [--duration S] [--scenario NAME] [--repeats N] [--profile]

Runs, in one process and one after the other:

1. the whole walking diagram of the scenario (plant, scene graph, pose
   sensor, gait-state system, VLS controller, loggers; no Meshcat);
2. the same plant (same humanoid, ground, time step, SAP) alone, holding the
   scenario's initial posture with Drake's own joint PD on every actuator
   (no Python system in the loop): the issue's reference, "the plant
   stepping alone";
3. the same plant alone *walking the same walk*: the walking plant of the
   scenario (diagrams.walking.add_walking_plant, with its joint PD gains),
   its actuation and PD desired-state inputs replayed from C++
   TrajectorySources (zero-order holds of what the plant read at each of its
   steps in a recording walk, made once beforehand and not timed). The
   replayed run reproduces the walk (the script prints the largest
   difference of the final states), so the plant does the same contact work
   as in run 1: the difference of runs 1 and 3 is what the project's systems
   cost. Standing (run 2) is cheaper for the plant than walking (impacts,
   changing contact sets), so ratio 1/2 also counts that extra plant work.

Both start from the scenario's initial state and simulate ``--duration``
seconds (or until the walking run falls, in which case the plant-only runs
cover the same simulated time). Prints the real-time factors and the ratios
(plant alone / whole diagram: the factor the project's systems cost).

The walking run stops at a fall with vls-walk's own monitor
(diagrams.walking.FallMonitor: head and pelvis heights every
``fall.check_period_s``), so the diagram is timed as vls-walk runs it.

The ratios are of wall times (perf_counter), measured in one run. The CPU
time of the process (process_time) is printed beside them: on a shared
machine it is less disturbed by other processes. ``--repeats N`` measures
N (walk, plant, replay) triples in the process and prints each ratio and the
range. ``--profile`` adds the time per 3 ms control cycle of each of the
project's systems (perf_counter around their Python callbacks, in a separate
walking run, so that the timed runs are not slowed by it).
"""

import argparse
import collections
import copy
import functools
import time

import numpy as np

from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
from pydrake.multibody.tree import PdControllerGains
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, TrajectorySource
from pydrake.trajectories import PiecewisePolynomial

from diagrams.scenario import load_scenario
from diagrams.walking import FallMonitor, add_walking_plant, build_walking_diagram
from models.humanoid import add_ground, add_humanoid


def _timed_run(simulator, duration, cpu):
    """Initializes and advances the simulator to `duration`; wall seconds (CPU seconds appended to cpu)."""
    simulator.Initialize()
    start, start_cpu = time.perf_counter(), time.process_time()
    simulator.AdvanceTo(duration)
    wall = time.perf_counter() - start
    if cpu is not None:
        cpu.append(time.process_time() - start_cpu)
    return wall

def _walking_simulator(scenario):
    """(simulator, root context, handles) of the walking diagram, as vls-walk runs it (fall monitor on)."""
    diagram, handles = build_walking_diagram(scenario)
    simulator = Simulator(diagram)
    root = simulator.get_mutable_context()
    handles.set_initial_state(root)
    simulator.set_monitor(FallMonitor(diagram, handles, root, scenario.fall))
    return simulator, root, handles


def _walking_rtf(scenario, duration, *, cpu=None):
    """(simulated time, wall time, initial state) of the walking run.

    cpu: a list to which the run's CPU time (process_time) is appended.
    """
    simulator, root, handles = _walking_simulator(scenario)
    wall = _timed_run(simulator, duration, cpu)
    return root.get_time(), wall, handles.initial_state


def _plant_alone_rtf(scenario, duration, initial_state, *, cpu=None):
    builder = DiagramBuilder()
    plant, _ = AddMultibodyPlant(MultibodyPlantConfig(
        time_step=scenario.plant_time_step_s,
        discrete_contact_approximation=scenario.contact_approximation), builder)
    add_ground(plant, friction=scenario.ground_friction)
    humanoid = add_humanoid(plant)
    for name in humanoid.actuated_joint_names:
        plant.GetJointActuatorByName(name).set_controller_gains(PdControllerGains(p=2000.0, d=50.0))
    plant.Finalize()
    context = plant.CreateDefaultContext()
    plant.SetPositionsAndVelocities(context, initial_state)
    q = plant.GetPositions(context)
    qd = [q[plant.get_joint_actuator(i).joint().position_start()]
          for i in plant.GetJointActuatorIndices(humanoid.model_instance)]
    desired = builder.AddSystem(ConstantVectorSource(np.concatenate([qd, np.zeros(len(qd))])))
    builder.Connect(desired.get_output_port(), plant.get_desired_state_input_port(humanoid.model_instance))
    zero = builder.AddSystem(ConstantVectorSource(np.zeros(plant.num_actuators())))
    builder.Connect(zero.get_output_port(), plant.get_actuation_input_port())
    diagram = builder.Build()
    simulator = Simulator(diagram)
    root = simulator.get_mutable_context()
    plant.SetPositionsAndVelocities(plant.GetMyMutableContextFromRoot(root), initial_state)
    wall = _timed_run(simulator, duration, cpu)
    return duration, wall


def _record_plant_inputs(scenario, duration):
    """What the walking plant reads at each of its steps, from one (untimed) walking run.

    Returns a dict: "times" [s] (the plant's step times), "actuation"
    (nu x N), "pd_desired_state" (2 nu x N, or None without joint PDs),
    "final_state" (the humanoid's [q; v] at the end), "simulated_s". The
    walk's loggers publish at the plant's time step here: a logger publishing
    at t logs the values that the plant's step at t reads.
    """
    recording = copy.deepcopy(scenario)
    recording.logging.log_period_s = scenario.plant_time_step_s
    simulator, root, handles = _walking_simulator(recording)
    simulator.Initialize()
    simulator.AdvanceTo(duration)
    actuation = handles.loggers["actuation"].FindLog(root)
    desired = handles.loggers.get("pd_desired_state")
    plant = handles.plant
    return {
        "times": actuation.sample_times().copy(),
        "actuation": actuation.data().copy(),
        "pd_desired_state": None if desired is None else desired.FindLog(root).data().copy(),
        "final_state": plant.GetPositionsAndVelocities(
            plant.GetMyContextFromRoot(root), handles.humanoid.model_instance).copy(),
        "initial_state": handles.initial_state,
        "simulated_s": root.get_time(),
    }


def _zero_order_hold(times, values, time_step):
    """A ZOH holding values[:, k] on [t_k - dt/2, t_k + dt/2): unambiguous at the step times."""
    breaks = np.append(times - 0.5 * time_step, times[-1] + 0.5 * time_step)
    return PiecewisePolynomial.ZeroOrderHold(breaks, np.hstack([values, values[:, -1:]]))


def _replay_rtf(scenario, recorded, *, cpu=None):
    """(wall time, largest |final state - walk's final state|) of the walking plant replaying its inputs."""
    builder = DiagramBuilder()
    walking_plant = add_walking_plant(builder, scenario)
    plant, instance = walking_plant.plant, walking_plant.humanoid.model_instance
    time_step = scenario.plant_time_step_s
    actuation = builder.AddNamedSystem("recorded_actuation", TrajectorySource(
        _zero_order_hold(recorded["times"], recorded["actuation"], time_step)))
    builder.Connect(actuation.get_output_port(), plant.get_actuation_input_port())
    if recorded["pd_desired_state"] is not None:
        desired = builder.AddNamedSystem("recorded_pd_desired_state", TrajectorySource(
            _zero_order_hold(recorded["times"], recorded["pd_desired_state"], time_step)))
        builder.Connect(desired.get_output_port(), plant.get_desired_state_input_port(instance))
    diagram = builder.Build()
    diagram.set_name("walking_plant_replay")
    simulator = Simulator(diagram)
    root = simulator.get_mutable_context()
    plant_context = plant.GetMyMutableContextFromRoot(root)
    plant.SetPositionsAndVelocities(plant_context, instance, recorded["initial_state"])
    wall = _timed_run(simulator, recorded["simulated_s"], cpu)
    final = plant.GetPositionsAndVelocities(plant_context, instance)
    return wall, float(np.max(np.abs(final - recorded["final_state"])))


# The project's Python callbacks timed by --profile: (module, class, method, label). The
# controller's update evaluates its X_HR and gait_report inputs, so the pose sensor's and
# the gait state's output calculations run inside it ("of which").
_PROFILED = (
    ("systems.vls_controller", "VlsController", "_Update", "VLS controller update"),
    ("systems.support_rooted", "SupportRootedDynamics", "Calc", "  of which support-rooted chain"),
    ("systems.pose_sensor", "HeadPoseSensor", "_CalcExact", "  of which pose sensor X_HR"),
    ("systems.pose_sensor", "HeadPoseSensor", "_CalcSampled", "  of which pose sensor X_HR"),
    ("systems.gait_state", "GaitStateSystem", "_calc_gait_report", "  of which gait_report output"),
    ("systems.gait_state", "GaitStateSystem", "_update", "gait-state update"),
    ("systems.pose_sensor", "HeadPoseSensor", "_Sample", "pose sensor sample"),
)


def _profile(scenario, duration):
    """Per-system time per control cycle [us] in one walking run (wrapped callbacks)."""
    import importlib
    total = collections.defaultdict(float)
    saved = []
    for module_name, class_name, method, label in _PROFILED:
        cls = getattr(importlib.import_module(module_name), class_name)
        original = cls.__dict__.get(method)
        if original is None:
            continue

        def timed(*args, _f=original, _label=label, **kwargs):
            start = time.perf_counter()
            try:
                return _f(*args, **kwargs)
            finally:
                total[_label] += time.perf_counter() - start

        saved.append((cls, method, original))
        setattr(cls, method, functools.wraps(original)(timed))
    try:
        sim_time, wall, _ = _walking_rtf(scenario, duration)
    finally:
        for cls, method, original in saved:
            setattr(cls, method, original)
    cycles = sim_time / scenario.controller.control_period_s
    labels = dict.fromkeys(label for *_, label in _PROFILED if label in total)
    return wall, cycles, {label: 1e6 * total[label] / cycles for label in labels}


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=3.0)
    parser.add_argument("--scenario", default="default")
    parser.add_argument("--repeats", type=int, default=1,
                        help="(walk, plant alone) pairs measured in this process")
    parser.add_argument("--profile", action="store_true",
                        help="also time each of the project's systems per control cycle")
    args = parser.parse_args(argv)
    scenario = load_scenario(args.scenario)
    # The walking systems only: the DRM monitor has its own benchmark
    # (benchmarks/bench_monitor.py), so it is off here even where the
    # scenario enables it (the default does, for the Meshcat ellipsoids).
    scenario.drm_monitor.enabled = False
    print(f"scenario {scenario.name}, plant time step {scenario.plant_time_step_s:g} s, "
          f"controller period {scenario.controller.control_period_s:g} s")
    recorded = _record_plant_inputs(scenario, args.duration)
    ratios = collections.defaultdict(list)
    for repeat in range(max(1, args.repeats)):
        cpu_walk, cpu_plant, cpu_replay = [], [], []
        sim_walk, wall_walk, x0 = _walking_rtf(scenario, args.duration, cpu=cpu_walk)
        sim_plant, wall_plant = _plant_alone_rtf(scenario, sim_walk, x0, cpu=cpu_plant)
        wall_replay, replay_error = _replay_rtf(scenario, recorded, cpu=cpu_replay)
        sim_replay = recorded["simulated_s"]
        rtf_walk, rtf_plant = sim_walk / wall_walk, sim_plant / wall_plant
        rtf_replay = sim_replay / wall_replay
        if args.repeats > 1:
            print(f"run {repeat + 1}:")
        print(f"whole walking diagram   : {sim_walk:6.3f} s simulated in {wall_walk:6.2f} s wall, "
              f"real-time factor {rtf_walk:5.2f}")
        print(f"plant alone standing    : {sim_plant:6.3f} s simulated in {wall_plant:6.2f} s wall, "
              f"real-time factor {rtf_plant:5.2f} (Drake PD on every joint)")
        print(f"plant alone, same walk  : {sim_replay:6.3f} s simulated in {wall_replay:6.2f} s wall, "
              f"real-time factor {rtf_replay:5.2f} (inputs replayed; final state off by "
              f"{replay_error:.1e})")
        print(f"ratio plant standing / whole diagram : {rtf_plant / rtf_walk:5.2f}   "
              f"CPU time: {cpu_walk[0] / cpu_plant[0]:5.2f}")
        print(f"ratio plant same walk / whole diagram: {rtf_replay / rtf_walk:5.2f}   "
              f"CPU time: {cpu_walk[0] / cpu_replay[0]:5.2f} (the project's systems cost "
              f"{100 * (rtf_replay / rtf_walk - 1):.0f} % of the plant's own time)")
        ratios["standing"].append(rtf_plant / rtf_walk)
        ratios["standing, CPU"].append(cpu_walk[0] / cpu_plant[0])
        ratios["same walk"].append(rtf_replay / rtf_walk)
        ratios["same walk, CPU"].append(cpu_walk[0] / cpu_replay[0])
    if args.repeats > 1:
        for name, values in ratios.items():
            print(f"ratio ({name}) over {len(values)} runs: {min(values):.2f} .. {max(values):.2f}")
    if args.profile:
        wall, cycles, per_cycle = _profile(scenario, args.duration)
        print(f"per {1e3 * scenario.controller.control_period_s:g} ms control cycle "
              f"(profiled walking run, {1e6 * wall / cycles:.0f} us per cycle in all):")
        for label, us in per_cycle.items():
            print(f"  {label:40s} {us:7.1f} us")
        own = sum(us for label, us in per_cycle.items() if not label.startswith(" "))
        print(f"  {'Python callbacks of the project, in all':40s} {own:7.1f} us "
              f"(the rest: plant, Drake framework, loggers, monitor)")


if __name__ == "__main__":
    main()
