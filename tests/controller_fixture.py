"""A VlsController alone with its inputs fixed, as Drake's LeafSystem tests build a system."""

from pydrake.common.value import AbstractValue

from systems.vls_controller import VlsController


def fixed_controller(plant, humanoid, support_rooted, config, report, context, X_HR, X_WR, t):
    """(controller, its context) at time t with X_HR, report and the plant state of `context` fixed.

    The initialization event sets the rule memory and computes the first sample.
    """
    controller = VlsController(plant=plant, humanoid=humanoid, support_rooted=support_rooted,
                               config=config, X_WR=X_WR, gait_report_model=report)
    c = controller.CreateDefaultContext()
    controller.GetInputPort("X_HR").FixValue(c, AbstractValue.Make(X_HR))
    controller.GetInputPort("gait_report").FixValue(c, AbstractValue.Make(report))
    controller.GetInputPort("state").FixValue(c, plant.GetPositionsAndVelocities(context))
    c.SetTime(t)
    controller.ExecuteInitializationEvents(c)
    return controller, c
