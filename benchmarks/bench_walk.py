"""Real-time factor of the walking diagram against the same plant stepping alone.

    python benchmarks/bench_walk.py [--duration S] [--scenario NAME]

Runs, in one process and one after the other:

1. the whole walking diagram of the scenario (plant, scene graph, pose
   sensor, gait-state system, VLS controller, loggers; no Meshcat);
2. the same plant (same humanoid, ground, time step, SAP) alone, holding the
   scenario's initial posture with Drake's own joint PD on every actuator
   (no Python system in the loop).

Both start from the scenario's initial state and simulate ``--duration``
seconds (or until the walking run falls, in which case the plant-only run
covers the same simulated time). Prints both real-time factors and their
ratio (plant alone / whole diagram: the factor the project's systems cost).
"""

import argparse
import time

import numpy as np

from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
from pydrake.multibody.tree import PdControllerGains
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder, EventStatus
from pydrake.systems.primitives import ConstantVectorSource

from diagrams.scenario import load_scenario
from diagrams.walking import build_walking_diagram
from models.humanoid import add_ground, add_humanoid


def _walking_rtf(scenario, duration):
    diagram, handles = build_walking_diagram(scenario)
    simulator = Simulator(diagram)
    root = simulator.get_mutable_context()
    handles.set_initial_state(root)
    plant = handles.plant
    plant_context = plant.GetMyContextFromRoot(root)
    waist = plant.GetBodyByName("waist")

    def monitor(context):
        if plant.EvalBodyPoseInWorld(plant_context, waist).translation()[2] < scenario.fall.min_pelvis_height_m:
            return EventStatus.ReachedTermination(diagram, "fell")
        return EventStatus.DidNothing()

    simulator.set_monitor(monitor)
    simulator.Initialize()
    start = time.perf_counter()
    simulator.AdvanceTo(duration)
    wall = time.perf_counter() - start
    return root.get_time(), wall, handles.initial_state


def _plant_alone_rtf(scenario, duration, initial_state):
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
    simulator.Initialize()
    start = time.perf_counter()
    simulator.AdvanceTo(duration)
    return duration, time.perf_counter() - start


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=3.0)
    parser.add_argument("--scenario", default="default")
    args = parser.parse_args(argv)
    scenario = load_scenario(args.scenario)
    # The walking systems only: the DRM monitor has its own benchmark
    # (benchmarks/bench_monitor.py), so it is off here even where the
    # scenario enables it (the default does, for the Meshcat ellipsoids).
    scenario.drm_monitor.enabled = False
    sim_walk, wall_walk, x0 = _walking_rtf(scenario, args.duration)
    sim_plant, wall_plant = _plant_alone_rtf(scenario, sim_walk, x0)
    rtf_walk, rtf_plant = sim_walk / wall_walk, sim_plant / wall_plant
    print(f"scenario {scenario.name}, plant time step {scenario.plant_time_step_s:g} s, "
          f"controller period {scenario.controller.control_period_s:g} s")
    print(f"whole walking diagram : {sim_walk:6.3f} s simulated in {wall_walk:6.2f} s wall, "
          f"real-time factor {rtf_walk:5.2f}")
    print(f"plant alone (Drake PD): {sim_plant:6.3f} s simulated in {wall_plant:6.2f} s wall, "
          f"real-time factor {rtf_plant:5.2f}")
    print(f"ratio plant-alone / whole diagram: {rtf_plant / rtf_walk:5.2f} "
          f"(the project's systems cost {100 * (rtf_plant / rtf_walk - 1):.0f} % on top of the plant)")


if __name__ == "__main__":
    main()
