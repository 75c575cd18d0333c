"""HeadPoseSensor: pose against the plant and a hand computation, latency, noise, drops."""

import numpy as np
import pytest

from pydrake.math import RigidTransform, RollPitchYaw, RotationMatrix
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph
from pydrake.multibody.tree import PrismaticJoint, SpatialInertia, UnitInertia
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from systems.pose_sensor import HeadPoseSensor, rotation_vector


def _homogeneous(rpy, p):
    T = np.eye(4)
    T[:3, :3] = RotationMatrix(RollPitchYaw(rpy)).matrix()
    T[:3, 3] = p
    return T


def _build(sensor_kwargs, *, speed=0.0, gravity=False):
    """A plant with a 'head' body on a prismatic-x joint and a welded target body."""
    builder = DiagramBuilder()
    plant, _ = AddMultibodyPlantSceneGraph(builder, time_step=1e-3)
    inertia = SpatialInertia(1.0, np.zeros(3), UnitInertia.SolidSphere(0.1))
    head = plant.AddRigidBody("head", inertia)
    target = plant.AddRigidBody("target", inertia)
    X_WR = RigidTransform(RollPitchYaw(0.1, -0.2, 0.3), [4.0, 0.5, 1.5])
    plant.WeldFrames(plant.world_frame(), target.body_frame(), X_WR)
    slide = plant.AddJoint(PrismaticJoint(
        "slide", plant.world_frame(), head.body_frame(), [1.0, 0.0, 0.0]))
    if not gravity:
        plant.mutable_gravity_field().set_gravity_vector([0, 0, 0])
    plant.Finalize()
    sensor = builder.AddSystem(HeadPoseSensor(
        plant=plant, head_body_index=head.index(), target_body_index=target.index(),
        **sensor_kwargs))
    builder.Connect(plant.get_state_output_port(), sensor.get_input_port(0))
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    plant_context = plant.GetMyContextFromRoot(context)
    slide.set_translation(plant_context, 0.3)
    slide.set_translation_rate(plant_context, speed)
    return diagram, plant, sensor, head, target, X_WR, context


def test_ports_named():
    _, plant, _, head, target, _, _ = _build({})
    sensor = HeadPoseSensor(plant=plant, head_body_index=head.index(),
                            target_body_index=target.index())
    assert sensor.get_input_port(0).get_name() == "state"
    assert sensor.get_input_port(0).size() == plant.num_multibody_states()
    assert sensor.get_output_port(0).get_name() == "X_HR"


def test_pose_follows_the_state_input_alone():
    """The sensor's own plant context follows its state input: a fixed state gives the
    pose of that state, whatever the plant's context holds."""
    _, plant, _, head, target, X_WR, _ = _build({})
    sensor = HeadPoseSensor(plant=plant, head_body_index=head.index(),
                            target_body_index=target.index())
    context = sensor.CreateDefaultContext()
    for x in (0.3, -1.25):
        sensor.get_input_port(0).FixValue(context, [x, 0.0])
        X_HR = sensor.get_output_port(0).Eval(context)
        expected = RigidTransform([x, 0.0, 0.0]).inverse().multiply(X_WR)
        np.testing.assert_allclose(X_HR.GetAsMatrix4(), expected.GetAsMatrix4(), atol=1e-12)


def test_exact_pose_equals_plant_and_hand_computation():
    X_BH = RigidTransform(RollPitchYaw(0.0, 0.15, 0.0), [0.05, 0.0, 0.1])
    diagram, plant, sensor, head, target, X_WR, context = _build({"X_BH": X_BH})
    X_HR = sensor.get_output_port(0).Eval(sensor.GetMyContextFromRoot(context))
    # Route 1: the plant's own relative transform, shifted by the camera offset.
    plant_context = plant.GetMyContextFromRoot(context)
    X_BR = plant.CalcRelativeTransform(plant_context, head.body_frame(), target.body_frame())
    expected = X_BH.inverse().multiply(X_BR)
    np.testing.assert_allclose(X_HR.GetAsMatrix4(), expected.GetAsMatrix4(), atol=1e-12)
    # Route 2: 4x4 matrices by hand (head at x = 0.3, identity orientation).
    T_WB = np.eye(4)
    T_WB[0, 3] = 0.3
    T_WR = _homogeneous([0.1, -0.2, 0.3], [4.0, 0.5, 1.5])
    T_BH = _homogeneous([0.0, 0.15, 0.0], [0.05, 0.0, 0.1])
    T_HR = np.linalg.inv(T_WB @ T_BH) @ T_WR
    np.testing.assert_allclose(X_HR.GetAsMatrix4(), T_HR, atol=1e-12)


def test_sampling_and_latency_follow_a_moving_head():
    period, latency, speed = 0.01, 0.03, 0.5
    diagram, plant, sensor, head, target, X_WR, context = _build(
        {"sample_period_s": period, "latency_s": latency}, speed=speed)
    assert sensor.buffer_length == 4
    simulator = Simulator(diagram, context)
    simulator.Initialize()
    sensor_context = sensor.GetMyContextFromRoot(context)
    for t in (0.005, 0.052, 0.1235, 0.2049, 0.3071):  # between ticks
        simulator.AdvanceTo(t)
        X_HR = sensor.get_output_port(0).Eval(sensor_context)
        # Newest sample taken at the last tick k*period <= t; the output is the
        # one 'latency' older, clamped at the initial fill (t = 0). A sample at
        # tick t_k sees the plant state of its step, x(t_k) or x(t_k + h)
        # (h = 1 ms plant step): allow that one step, far below the 15 mm a
        # missing latency would make or the 5 mm of a missing hold.
        t_sample = max(np.floor(t / period + 1e-9) * period - latency, 0.0)
        x_head = 0.3 + speed * t_sample
        p_WH = X_WR.multiply(X_HR.inverse()).translation()
        assert p_WH[0] == pytest.approx(x_head + 0.5 * speed * 1e-3, abs=0.5 * speed * 1e-3 + 1e-9), t


def _run_constant(sensor_kwargs, n):
    """Samples a head at rest n times; returns the measured X_HR list and the truth."""
    diagram, plant, sensor, head, target, X_WR, context = _build(sensor_kwargs)
    plant_context = plant.GetMyContextFromRoot(context)
    X_true = plant.CalcRelativeTransform(plant_context, head.body_frame(), target.body_frame())
    simulator = Simulator(diagram, context)
    simulator.Initialize()
    sensor_context = sensor.GetMyContextFromRoot(context)
    period = sensor_kwargs["sample_period_s"]
    out = []
    for k in range(1, n + 1):
        simulator.AdvanceTo(k * period)
        # Eval returns a view of the cache: copy before the next step overwrites it.
        out.append(RigidTransform(sensor.get_output_port(0).Eval(sensor_context)))
    return out, X_true


def test_noise_statistics():
    sigma_p, sigma_a, n = 0.01, 0.02, 1500
    measured, X_true = _run_constant(
        {"sample_period_s": 1e-3, "position_noise_std_m": sigma_p,
         "angle_noise_std_rad": sigma_a, "seed": 7}, n)
    dp = np.array([X.translation() - X_true.translation() for X in measured])
    da = np.array([rotation_vector(X.rotation().multiply(X_true.rotation().inverse()))
                   for X in measured])
    for d, sigma in ((dp, sigma_p), (da, sigma_a)):
        np.testing.assert_allclose(d.mean(axis=0), 0.0, atol=4 * sigma / np.sqrt(n))
        np.testing.assert_allclose(d.std(axis=0), sigma, rtol=0.08)


def test_dropped_frames_hold_and_determinism():
    kwargs = {"sample_period_s": 1e-3, "position_noise_std_m": 0.01,
              "drop_probability": 0.3, "seed": 3}
    measured, _ = _run_constant(kwargs, 1000)
    p = np.array([X.translation() for X in measured])
    repeats = np.all(p[1:] == p[:-1], axis=1).mean()
    assert repeats == pytest.approx(0.3, abs=0.05)
    again, _ = _run_constant(kwargs, 50)
    np.testing.assert_array_equal(np.array([X.translation() for X in again]), p[:50])
    other, _ = _run_constant(dict(kwargs, seed=4), 50)
    assert not np.array_equal(np.array([X.translation() for X in other]), p[:50])


def test_bad_options_rejected():
    _, plant, _, head, target, _, _ = _build({})
    bodies = dict(plant=plant, head_body_index=head.index(), target_body_index=target.index())
    with pytest.raises(ValueError, match="latency"):
        HeadPoseSensor(**bodies, latency_s=0.01)
    with pytest.raises(ValueError, match="whole number"):
        HeadPoseSensor(**bodies, sample_period_s=0.01, latency_s=0.015)
    with pytest.raises(ValueError, match="noise"):
        HeadPoseSensor(**bodies, position_noise_std_m=0.1)





def _sensor_alone(**kwargs):
    """A sensor alone on the prismatic-head plant, with its state input fixed at x = 0.3 m."""
    _, plant, _, head, target, X_WR, _ = _build({})
    sensor = HeadPoseSensor(plant=plant, head_body_index=head.index(),
                            target_body_index=target.index(), **kwargs)
    context = sensor.CreateDefaultContext()
    sensor.get_input_port(0).FixValue(context, [0.3, 0.0])
    return sensor, context, X_WR


def test_sampled_output_before_the_first_sample_is_the_exact_pose():
    """Before its initialization event the sampled sensor outputs the pose the event fills with.

    Drake computes every initialization update from the context before any applies, so a
    downstream system's initialization event (the VLS controller's, whose torque drives the
    plant's first step) reads this output before the fill. It used to be the identity
    placeholder: the target at the head's origin, which gave bent_knee_paced a 1.7 kN m kick
    for the first 1 ms step and felled it at 1.33 s with any sampled camera.
    """
    exact, exact_context, X_WR = _sensor_alone()
    expected = exact.get_output_port(0).Eval(exact_context).GetAsMatrix4()
    np.testing.assert_allclose(
        expected, RigidTransform([0.3, 0.0, 0.0]).inverse().multiply(X_WR).GetAsMatrix4(),
        atol=1e-12)
    for kwargs in ({"sample_period_s": 1e-3}, {"sample_period_s": 0.017, "latency_s": 0.034},
                   {"sample_period_s": 0.017, "latency_s": 0.017, "position_noise_std_m": 0.01,
                    "angle_noise_std_rad": 0.02}):
        sensor, context, _ = _sensor_alone(**kwargs)
        # Default state (no event yet): the exact pose, bit for bit.
        np.testing.assert_array_equal(sensor.get_output_port(0).Eval(context).GetAsMatrix4(),
                                      expected)
        # After the initialization event (the fill, noise-free): the same pose.
        simulator = Simulator(sensor, context)
        simulator.Initialize()
        np.testing.assert_array_equal(sensor.get_output_port(0).Eval(context).GetAsMatrix4(),
                                      expected)
        # Once filled the output is held: a new state does not reach it before a sample.
        sensor.get_input_port(0).FixValue(context, [1.1, 0.0])
        np.testing.assert_array_equal(sensor.get_output_port(0).Eval(context).GetAsMatrix4(),
                                      expected)


def test_a_downstream_initialization_event_sees_the_true_pose():
    """In a diagram, a system's initialization event reads the sampled sensor's true pose."""
    from pydrake.common.value import AbstractValue
    from pydrake.systems.framework import LeafSystem

    class InitialReader(LeafSystem):
        def __init__(self):
            super().__init__()
            self.port = self.DeclareAbstractInputPort(
                "X_HR", AbstractValue.Make(RigidTransform()))
            self.seen = []
            self.DeclareInitializationDiscreteUpdateEvent(update=self._read)
            self.DeclareDiscreteState(1)

        def _read(self, context, discrete_state):
            self.seen.append(RigidTransform(self.port.Eval(context)).GetAsMatrix4())

    for kwargs in ({}, {"sample_period_s": 1e-3}, {"sample_period_s": 0.017, "latency_s": 0.017}):
        builder = DiagramBuilder()
        plant, _ = AddMultibodyPlantSceneGraph(builder, time_step=1e-3)
        inertia = SpatialInertia(1.0, np.zeros(3), UnitInertia.SolidSphere(0.1))
        head = plant.AddRigidBody("head", inertia)
        target = plant.AddRigidBody("target", inertia)
        plant.WeldFrames(plant.world_frame(), target.body_frame(), RigidTransform([4.0, 0.5, 1.5]))
        plant.AddJoint(PrismaticJoint("slide", plant.world_frame(), head.body_frame(), [1, 0, 0]))
        plant.Finalize()
        sensor = builder.AddSystem(HeadPoseSensor(
            plant=plant, head_body_index=head.index(), target_body_index=target.index(),
            **kwargs))
        reader = builder.AddSystem(InitialReader())
        builder.Connect(plant.get_state_output_port(), sensor.get_input_port(0))
        builder.Connect(sensor.get_output_port(0), reader.port)
        simulator = Simulator(builder.Build())
        plant.GetJointByName("slide").set_translation(
            plant.GetMyMutableContextFromRoot(simulator.get_mutable_context()), 0.3)
        simulator.Initialize()
        assert len(reader.seen) == 1
        # The head at x = 0.3 m: the target 3.7 m ahead, 0.5 m left, 1.5 m up.
        np.testing.assert_allclose(reader.seen[0][:3, 3], [3.7, 0.5, 1.5], atol=1e-12)
