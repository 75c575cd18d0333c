"""A VlsController alone with its inputs fixed, as Drake's LeafSystem tests build a system;
and the welded reference model the controller tests compare its gravity torques with."""

from pydrake.common.value import AbstractValue
from pydrake.multibody.plant import MultibodyPlant

from models.humanoid import add_humanoid
from systems.vls_controller import make_vls_controller


def fixed_controller(plant, humanoid, support_rooted, config, report, context, X_HR, X_WR, t,
                     ground_slope_rad=0.0):
    """(controller, its context) at time t with X_HR, report and the plant state of `context` fixed.

    support_rooted is not used (the controller has its own); ground_slope_rad
    is the scenario's ground slope the controller is told [rad]. The
    initialization event sets the rule memory and computes the first sample.
    """
    controller = make_vls_controller(plant=plant, humanoid=humanoid, config=config, X_WR=X_WR,
                                     gait_report_model=report, ground_slope_rad=ground_slope_rad)
    c = controller.CreateDefaultContext()
    controller.GetInputPort("X_HR").FixValue(c, AbstractValue.Make(X_HR))
    controller.GetInputPort("gait_report").FixValue(c, AbstractValue.Make(report))
    controller.GetInputPort("state").FixValue(c, plant.GetPositionsAndVelocities(context))
    c.SetTime(t)
    controller.ExecuteInitializationEvents(c)
    return controller, c


def welded_gravity_torques(plant, humanoid, context, weld_foot: str):
    """Drake's gravity generalized forces of a reference humanoid welded at weld_foot's
    sole, at the joint angles of `context` (the free plant's): (reference plant, tau_g)."""
    reference = MultibodyPlant(time_step=0.0)
    add_humanoid(reference, weld_foot=weld_foot)
    reference.Finalize()
    reference_context = reference.CreateDefaultContext()
    for name in humanoid.actuated_joint_names:
        reference.GetJointByName(name).set_angle(
            reference_context, plant.GetJointByName(name).get_angle(context))
    return reference, reference.CalcGravityGeneralizedForces(reference_context)
