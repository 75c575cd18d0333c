"""Real-time factor of the walking diagram against the same plant stepping alone.

    python benchmarks/bench_walk.py [--duration S] [--scenario NAME] [--repeats N]
                                    [--chunk S | --sequential] [--profile | --stages]

Measures three simulators of the same scenario, in one process:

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

All three start from the scenario's initial state and simulate
``--duration`` seconds (or until the walking run falls, in which case the
plant-only runs cover the same simulated time).

Interleaved (the default): the three simulators advance in turns, ``--chunk``
simulated seconds at a time (walk, standing, replay; the order rotates from
chunk to chunk), each turn timed. On a shared virtual machine the speed of
the CPU drifts by tens of per cent within seconds; interleaving puts the
three runs under the same drift, so their ratio is steadier than that of
three runs made one after the other (``--sequential``, the older way). The
script prints each simulator's total, the ratios of the totals, and the
median and range of the per-chunk ratios.

The walking run stops at a fall with vls-walk's own monitor
(diagrams.walking.FallMonitor: head and pelvis heights every
``fall.check_period_s``), so the diagram is timed as vls-walk runs it.

The ratios are of wall times (perf_counter), measured in one run. The CPU
time of the process (process_time) is printed beside them. ``--repeats N``
measures N (walk, standing, replay) triples in the process and prints each
ratio and the range. ``--profile`` adds the time per 3 ms control cycle of
each of the project's systems (perf_counter around their Python callbacks, in
a separate walking run, so that the timed runs are not slowed by it).

``--stages`` measures where the diagram's extra time goes, instead of the
three runs above: the walking diagram is timed with the project's systems'
computations replaced, stage by stage, by what they wrote in a recording
walk (each update sets its discrete state to the values recorded at its
time: the same walk, bit for bit, which the script checks):

1. the walk, as vls-walk runs it;
2. the controller's update replayed, its inputs still evaluated (the pose
   sensor's X_HR, the gait report, the state), as its update evaluates them;
3. the controller's update replayed without evaluating its inputs;
4. the gait-state system's update replayed too;
5. the plant alone walking the same walk (run 3 above).

The differences of their times, in units of the plant's own time, are what
the controller's own computation (the law and its parts), its inputs, the
gait-state update and the rest (the Python systems' events and ports, the
framework, the loggers and the fall monitor) cost: stage 4 is the floor of
the diagram's design with no control computation at all.
"""

import argparse
import collections
import contextlib
import copy
import functools
import time

import numpy as np

from pydrake.multibody.plant import AddMultibodyPlant
from pydrake.multibody.tree import PdControllerGains
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, TrajectorySource
from pydrake.trajectories import PiecewisePolynomial

from diagrams.scenario import load_scenario
from diagrams.walking import FallMonitor, add_walking_plant, build_walking_diagram
from models.humanoid import add_ground, add_humanoid
from systems.gait_state import GaitStateSystem
from systems.vls_law import VlsLaw


class _TimedSimulator:
    """A simulator advanced in timed turns: wall and CPU seconds summed over the turns."""

    def __init__(self, name, simulator):
        self.name = name
        self.simulator = simulator
        self.wall = 0.0
        self.cpu = 0.0
        self.turns = []  # (simulated s, wall s) of each turn

    def time(self) -> float:
        return self.simulator.get_context().get_time()

    def advance_to(self, t: float) -> None:
        start_time = self.time()
        start, start_cpu = time.perf_counter(), time.process_time()
        self.simulator.AdvanceTo(t)
        wall = time.perf_counter() - start
        self.wall += wall
        self.cpu += time.process_time() - start_cpu
        self.turns.append((self.time() - start_time, wall))

    @property
    def rtf(self) -> float:
        return self.time() / self.wall


def _walking_simulator(scenario):
    """(simulator, root context, handles) of the walking diagram, as vls-walk runs it (fall monitor on)."""
    diagram, handles = build_walking_diagram(scenario)
    simulator = Simulator(diagram)
    root = simulator.get_mutable_context()
    handles.set_initial_state(root)
    simulator.set_monitor(FallMonitor(diagram, handles, root, scenario.fall))
    return simulator, root, handles


def _standing_simulator(scenario, initial_state):
    """The scenario's plant alone, holding the initial posture with Drake's PD on every actuator."""
    builder = DiagramBuilder()
    plant, _ = AddMultibodyPlant(scenario.plant, builder)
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
    return simulator


def _record_plant_inputs(scenario, duration):
    """What the walking plant reads at each of its steps, from one (untimed) walking run.

    Returns a dict: "times" [s] (the plant's step times), "actuation"
    (nu x N), "pd_desired_state" (2 nu x N, or None without joint PDs),
    "final_state" (the humanoid's [q; v] at the end), "simulated_s". The
    walk's loggers publish at the plant's time step here: a logger publishing
    at t logs the values that the plant's step at t reads.
    """
    recording = copy.deepcopy(scenario)
    recording.logging.log_period_s = scenario.plant.time_step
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


def _replay_simulator(scenario, recorded):
    """(simulator, final-state error function) of the walking plant replaying its recorded inputs.

    The function returns the largest |final state - recorded walk's final
    state| once the simulator has advanced to recorded["simulated_s"].
    """
    builder = DiagramBuilder()
    walking_plant = add_walking_plant(builder, scenario)
    plant, instance = walking_plant.plant, walking_plant.humanoid.model_instance
    time_step = scenario.plant.time_step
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

    def final_state_error():
        final = plant.GetPositionsAndVelocities(plant_context, instance)
        return float(np.max(np.abs(final - recorded["final_state"])))

    return simulator, final_state_error


def _measure(scenario, recorded, duration, chunk):
    """Times the walk, the standing plant and the replay; chunk = None: one after the other.

    Returns (walk, standing, replay) _TimedSimulator objects and the replay's
    final-state error. Interleaved (chunk > 0), the simulators advance in
    turns of chunk simulated seconds, the order rotating from turn to turn.
    All three end where the recording walk ended (its fall, if it fell: the
    walk is deterministic, so the timed walk falls there too).
    """
    walk_simulator, _, handles = _walking_simulator(scenario)
    replay_simulator, replay_error = _replay_simulator(scenario, recorded)
    walk = _TimedSimulator("walk", walk_simulator)
    standing = _TimedSimulator("standing", _standing_simulator(scenario, handles.initial_state))
    replay = _TimedSimulator("replay", replay_simulator)
    for timed in (walk, standing, replay):
        timed.simulator.Initialize()
    _advance_all([walk, standing, replay], min(duration, recorded["simulated_s"]), chunk)
    error = replay_error() if replay.time() >= recorded["simulated_s"] - 1e-12 else float("nan")
    return walk, standing, replay, error


def _advance_all(timed, end, chunk):
    """Advances the _TimedSimulators to end [s]: one after the other (chunk None), else in turns.

    The first one leads: the others follow it to where it stops. In turns of
    chunk simulated seconds, the order rotates from turn to turn, so that the
    machine's drift hits them all alike.
    """
    lead = timed[0]
    if chunk is None:
        lead.advance_to(end)
        for run in timed[1:]:
            run.advance_to(lead.time())
        return
    order = list(timed)
    k = 0
    while lead.time() < end - 1e-12:
        target = min((k + 1) * chunk, end)
        for run in order:
            run.advance_to(target)
        order = order[1:] + order[:1]
        k += 1


def _recording(update, table):
    """update, then table[t] = each discrete group's new value (one recording walk)."""
    def recorded_update(self, context, discrete_state):
        update(self, context, discrete_state)
        table[context.get_time()] = [discrete_state.get_value(group).copy()
                                     for group in range(discrete_state.num_groups())]
    return recorded_update


def _replaying(table, *, evaluate_inputs):
    """An update that sets each discrete group to table[t], optionally evaluating the inputs first."""
    def replayed_update(self, context, discrete_state):
        if evaluate_inputs:
            for index in range(self.num_input_ports()):
                self.get_input_port(index).Eval(context)
        for group, value in enumerate(table[context.get_time()]):
            discrete_state.set_value(group, value)
    return replayed_update


@contextlib.contextmanager
def _updates_replaced(replacements):
    """Class update methods replaced while diagrams are built (events bind them at construction)."""
    saved = [(cls, name, cls.__dict__[name]) for cls, name, _ in replacements]
    try:
        for cls, name, function in replacements:
            setattr(cls, name, function)
        yield
    finally:
        for cls, name, function in saved:
            setattr(cls, name, function)


# The updates --stages replaces: (class, name of its update method).
_CONTROLLER_UPDATE = (VlsLaw, "_Update")
_GAIT_STATE_UPDATE = (GaitStateSystem, "_update")


def _measure_stages(scenario, duration, chunk):
    """Times the walk with the project's computations replaced stage by stage (see --stages).

    Returns [(label, _TimedSimulator, final-state error)] from the walk to
    the plant alone; the errors are NaN if the recording walk did not reach
    its end (it cannot, being deterministic, short of an interruption).
    """
    controller_table, gait_table = {}, {}
    recording = [(*_CONTROLLER_UPDATE, _recording(getattr(*_CONTROLLER_UPDATE), controller_table)),
                 (*_GAIT_STATE_UPDATE, _recording(getattr(*_GAIT_STATE_UPDATE), gait_table))]
    with _updates_replaced(recording):
        recorded = _record_plant_inputs(scenario, duration)
    stages = (
        ("walk (vls-walk's diagram)", []),
        ("controller's update replayed, inputs evaluated",
         [(*_CONTROLLER_UPDATE, _replaying(controller_table, evaluate_inputs=True))]),
        ("controller's update replayed",
         [(*_CONTROLLER_UPDATE, _replaying(controller_table, evaluate_inputs=False))]),
        ("controller's and gait state's updates replayed",
         [(*_CONTROLLER_UPDATE, _replaying(controller_table, evaluate_inputs=False)),
          (*_GAIT_STATE_UPDATE, _replaying(gait_table, evaluate_inputs=False))]),
    )
    runs = []
    for label, replacements in stages:
        with _updates_replaced(replacements):
            simulator, root, handles = _walking_simulator(scenario)
        plant, instance = handles.plant, handles.humanoid.model_instance
        plant_context = plant.GetMyContextFromRoot(root)

        def error(plant=plant, instance=instance, plant_context=plant_context):
            final = plant.GetPositionsAndVelocities(plant_context, instance)
            return float(np.max(np.abs(final - recorded["final_state"])))

        runs.append((label, _TimedSimulator(label, simulator), error))
    replay_simulator, replay_error = _replay_simulator(scenario, recorded)
    runs.append(("plant alone, same walk", _TimedSimulator("replay", replay_simulator), replay_error))
    for _, run, _ in runs:
        run.simulator.Initialize()
    _advance_all([run for _, run, _ in runs], min(duration, recorded["simulated_s"]), chunk)
    complete = runs[0][1].time() >= recorded["simulated_s"] - 1e-12
    return [(label, run, error() if complete else float("nan")) for label, run, error in runs]


def _print_stages(stages):
    """Each stage's time in units of the plant alone's, and what each replaced computation cost."""
    plant_wall = stages[-1][1].wall
    ratios = [run.wall / plant_wall for _, run, _ in stages]
    for (label, run, error), ratio in zip(stages, ratios):
        print(f"{label:48s}: {run.time():6.3f} s simulated in {run.wall:6.2f} s wall, "
              f"{ratio:5.2f} x the plant's time (final state off by {error:.1e})")
    costs = (("the controller's own computation (the law, its parts)", ratios[0] - ratios[1]),
             ("the controller's inputs (X_HR, gait report, state)", ratios[1] - ratios[2]),
             ("the gait-state update", ratios[2] - ratios[3]),
             ("the rest (events, ports, framework, loggers, monitor)", ratios[3] - ratios[4]))
    print("cost in units of the plant's own time in the same walk:")
    for label, cost in costs:
        print(f"  {label:56s} {cost:5.2f}")
    return ratios


def _chunk_ratios(plant_run, walk):
    """Per-turn ratios plant RTF / walk RTF (the same simulated span in both)."""
    return np.array([(s_p / w_p) / (s_w / w_w) for (s_p, w_p), (s_w, w_w)
                     in zip(plant_run.turns, walk.turns) if w_p > 0 and w_w > 0 and s_w > 0])


# The project's Python callbacks timed by --profile: (module, class, method, label). The
# controller's update evaluates its X_HR and gait_report inputs, so the pose sensor's and
# the gait state's output calculations run inside it ("of which").
_PROFILED = (
    ("systems.vls_law", "VlsLaw", "_Update", "VLS controller update"),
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
        simulator, root, _ = _walking_simulator(scenario)
        walk = _TimedSimulator("walk", simulator)
        simulator.Initialize()
        walk.advance_to(duration)
        sim_time, wall = walk.time(), walk.wall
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
                        help="(walk, standing, replay) triples measured in this process")
    parser.add_argument("--chunk", type=float, default=0.25,
                        help="simulated seconds per turn of the interleaved runs [s]")
    parser.add_argument("--sequential", action="store_true",
                        help="run the three simulators one after the other, not interleaved")
    parser.add_argument("--profile", action="store_true",
                        help="also time each of the project's systems per control cycle")
    parser.add_argument("--stages", action="store_true",
                        help="time the walk with the project's computations replaced stage by stage "
                             "(where the diagram's extra time goes), instead of the three runs")
    args = parser.parse_args(argv)
    if not args.duration > 0.0:
        parser.error(f"--duration must be positive, got {args.duration}")
    if not args.sequential and not args.chunk > 0.0:
        parser.error(f"--chunk must be positive, got {args.chunk}")
    if args.stages and args.profile:
        parser.error("--stages and --profile measure different runs; give one of them")
    chunk = None if args.sequential else args.chunk
    scenario = load_scenario(args.scenario)
    # The walking systems only: the DRM monitor has its own benchmark
    # (benchmarks/bench_monitor.py), so it is off here even where the
    # scenario enables it (the default does, for the Meshcat ellipsoids).
    scenario.drm_monitor.enabled = False
    print(f"scenario {scenario.name}, plant time step {scenario.plant.time_step:g} s, "
          f"controller period {scenario.controller.control_period_s:g} s, "
          + ("one run after the other" if chunk is None else
             f"interleaved in turns of {chunk:g} s"))
    if args.stages:
        totals = []
        for repeat in range(max(1, args.repeats)):
            if args.repeats > 1:
                print(f"run {repeat + 1}:")
            totals.append(_print_stages(_measure_stages(scenario, args.duration, chunk)))
        if args.repeats > 1:
            print(f"whole diagram / plant alone over {len(totals)} runs: "
                  f"{min(t[0] for t in totals):.2f} .. {max(t[0] for t in totals):.2f}; "
                  f"with no control computation (both updates replayed): "
                  f"{min(t[3] for t in totals):.2f} .. {max(t[3] for t in totals):.2f}")
        return
    recorded = _record_plant_inputs(scenario, args.duration)
    ratios = collections.defaultdict(list)
    for repeat in range(max(1, args.repeats)):
        walk, standing, replay, replay_error = _measure(scenario, recorded, args.duration, chunk)
        if args.repeats > 1:
            print(f"run {repeat + 1}:")
        print(f"whole walking diagram   : {walk.time():6.3f} s simulated in {walk.wall:6.2f} s wall, "
              f"real-time factor {walk.rtf:5.2f}")
        print(f"plant alone standing    : {standing.time():6.3f} s simulated in {standing.wall:6.2f} s wall, "
              f"real-time factor {standing.rtf:5.2f} (Drake PD on every joint)")
        print(f"plant alone, same walk  : {replay.time():6.3f} s simulated in {replay.wall:6.2f} s wall, "
              f"real-time factor {replay.rtf:5.2f} (inputs replayed; final state off by "
              f"{replay_error:.1e})")
        for name, plant_run in (("standing", standing), ("same walk", replay)):
            ratio, cpu_ratio = plant_run.rtf / walk.rtf, walk.cpu / plant_run.cpu
            line = (f"ratio plant {name} / whole diagram{' ' if name == 'same walk' else '  '}: "
                    f"{ratio:5.2f}   CPU time: {cpu_ratio:5.2f}")
            if chunk is not None:
                per_turn = _chunk_ratios(plant_run, walk)
                line += (f"   per turn: median {np.median(per_turn):5.2f}, "
                         f"{np.min(per_turn):.2f} .. {np.max(per_turn):.2f} ({len(per_turn)} turns)")
            if name == "same walk":
                line += f" (the project's systems cost {100 * (ratio - 1):.0f} % of the plant's own time)"
            print(line)
            ratios[name].append(ratio)
            ratios[name + ", CPU"].append(cpu_ratio)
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
