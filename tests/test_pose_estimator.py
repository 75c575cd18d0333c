"""HeadPoseEstimator: the system alone with FixValue inputs, and the physics of short walks.

Alone, the estimator is fed what the pose sensor would give it (systems/
pose_sensor.py's timing: a frame captured at t_k = k * period is output from
t_k + latency) in a world where the support foot is fixed relative to the
target; the true X_HR is then the support foot's fixed pose composed with
the kinematics of the joint positions, computed here by the plant, and the
estimate must equal it to rounding while the frame itself is old. In a
short walk the estimate is compared with the plant's true X_HR and with the
raw (delayed) sensor.
"""

import numpy as np
import pytest

from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from diagrams.scenario import ScenarioError, load_scenario, load_scenario_from_string
from diagrams.walking import add_walking_plant, build_walking_diagram
from models.humanoid import standing_positions
from systems.gait_state import gait_vector, initial_report, GaitStateParams
from systems.pose_estimator import HeadPoseEstimator
from systems.pose_sensor import rotation_from_vector, rotation_vector

X_BH = RigidTransform([0.02, 0.0, 0.12])
# The support foot's fixed pose in the target frame, X_RF (arbitrary, not level).
X_RF_LEFT = RigidTransform(RollPitchYaw(0.02, -0.05, 0.1), [-5.8, 0.3, -1.5])


@pytest.fixture(scope="module")
def humanoid_plant():
    walking = add_walking_plant(DiagramBuilder(), load_scenario("high_gain"))
    return walking.plant, walking.humanoid


def _gait(side: str) -> np.ndarray:
    report = initial_report(GaitStateParams(initial_support_side=side))
    return gait_vector(report)


def _joint_trajectory(plant, humanoid, seed=0):
    """q(t): a standing pose with every joint swinging at its own frequency (base moving too)."""
    q0 = standing_positions(plant, humanoid)
    rng = np.random.default_rng(seed)
    amplitude = 0.3 * rng.random(q0.size)
    frequency = 0.5 + 2.0 * rng.random(q0.size)
    return lambda t: q0 + amplitude * np.sin(2 * np.pi * frequency * t)


def _X_FH(plant, side, q):
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, q)
    foot = plant.GetBodyByName(f"{side}_foot").body_frame()
    return plant.CalcRelativeTransform(context, foot, plant.GetBodyByName("head").body_frame()
                                       ).multiply(X_BH)


def _X_RF_right(plant, q_exchange):
    """The right foot's fixed pose after an exchange at the joint positions q_exchange."""
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, q_exchange)
    X_LR = plant.CalcRelativeTransform(context, plant.GetBodyByName("left_foot").body_frame(),
                                       plant.GetBodyByName("right_foot").body_frame())
    return X_RF_LEFT.multiply(X_LR)


class _World:
    """A consistent world: the support foot fixed relative to the target, the joints moving."""

    def __init__(self, plant, humanoid, *, exchange_at_s=None, freeze_s=0.0):
        self.plant = plant
        self._q = _joint_trajectory(plant, humanoid)
        self.exchange_at_s = exchange_at_s
        # The joints hold still from the exchange for freeze_s (both feet on the ground).
        self.freeze_s = freeze_s
        self._X_RF_right = (None if exchange_at_s is None
                            else _X_RF_right(plant, self._q(exchange_at_s)))

    def q(self, t):
        if self.exchange_at_s is not None and self.exchange_at_s <= t < self.exchange_at_s + self.freeze_s:
            t = self.exchange_at_s
        elif self.exchange_at_s is not None and t >= self.exchange_at_s + self.freeze_s:
            t = t - self.freeze_s
        return self._q(t)

    def support(self, t):
        return "left" if self.exchange_at_s is None or t < self.exchange_at_s else "right"

    def reported_support(self, t):
        """The support side in the gait state's report (the true one unless a test says not)."""
        return self.support(t)

    def X_HR(self, t):
        side = self.support(t)
        X_RF = X_RF_LEFT if side == "left" else self._X_RF_right
        return X_RF.multiply(_X_FH(self.plant, side, self.q(t))).inverse()

    def state(self, t):
        return np.concatenate([self.q(t), np.zeros(self.plant.num_velocities())])


def _make(plant, humanoid, **kwargs):
    estimator = HeadPoseEstimator(plant, humanoid, X_BH=X_BH, **kwargs)
    context = estimator.CreateDefaultContext()
    return estimator, context


def _fix(estimator, context, *, frame, state, side):
    estimator.GetInputPort("X_HR_measured").FixValue(context, frame)
    estimator.GetInputPort("state").FixValue(context, state)
    estimator.GetInputPort("gait_vector").FixValue(context, _gait(side))


def _X_HR(estimator, context):
    return RigidTransform(estimator.GetOutputPort("X_HR").Eval(context))  # a copy, not the cache


def _drive(estimator, context, world, *, period, latency, duration, check_period=0.003,
           check_offset=0.0005, frame_of=None, probes=(0.25, 0.5, 0.9)):
    """Feeds the estimator as the pose sensor and the walk would, with a Simulator.

    The camera's event at t_k sees the frame output before it (captured at
    t_{k-1} - latency) and the joint positions at t_k; a support-side check
    (every check_period from check_offset) the joint positions and support
    side of its time; between events the estimator sees the frame captured
    at t_k - latency and the joint positions of the moment. Returns (t,
    estimate, truth, frame) at the probe times (fractions of each period).
    frame_of(k, X_HR_true) gives the sensor's frame k (default: exact).
    """
    frame_of = frame_of or (lambda k, X: X)
    L = int(round(latency / period))
    frames = {}

    def frame(k):  # the frame captured at t_k (the sensor repeats frame 0 before it)
        k = max(k, 0)
        if k not in frames:
            frames[k] = frame_of(k, world.X_HR(k * period))
        return frames[k]

    def current(t):  # index of the last camera event at or before t
        return int(np.floor(t / period + 1e-9))

    n = int(round(duration / period))
    times = [(k * period, "camera") for k in range(n)]
    times += [(check_offset + j * check_period, "check")
              for j in range(int((duration - check_offset) / check_period) + 1)]
    times += [((k + f) * period, "probe") for k in range(n) for f in probes]
    _fix(estimator, context, frame=frame(0), state=world.state(0.0),
         side=world.reported_support(0.0))
    simulator = Simulator(estimator, context)
    assert simulator.get_context() is context
    simulator.Initialize()
    results = []
    for t, kind in sorted(times):
        simulator.AdvanceTo(t)  # events at t fire at the start of the next advance
        k = current(t)
        # The frame before the camera's event at t_k is frame k - 1 - L, after it frame k - L.
        shown = frame(k - 1 - L) if kind == "camera" else frame(k - L)
        _fix(estimator, context, frame=shown, state=world.state(t),
             side=world.reported_support(t))
        if kind == "probe":
            results.append((t, _X_HR(estimator, context), world.X_HR(t), shown))
    return results


def _pose_errors(pairs):
    """Position [m] and angle [rad] errors of (estimate, truth) pairs."""
    p = np.array([np.linalg.norm(a.translation() - b.translation()) for a, b in pairs])
    w = np.array([np.linalg.norm(rotation_vector(b.rotation().inverse().multiply(a.rotation())))
                  for a, b in pairs])
    return p, w


def test_ports_named(humanoid_plant):
    estimator, _ = _make(*humanoid_plant)
    assert [estimator.get_input_port(i).get_name() for i in range(estimator.num_input_ports())] == [
        "X_HR_measured", "state", "gait_vector"]
    assert [estimator.get_output_port(i).get_name()
            for i in range(estimator.num_output_ports())] == ["X_HR", "X_OH"]
    assert estimator.buffer_length == 0
    assert _make(*humanoid_plant, sample_period_s=0.01, latency_s=0.03)[0].buffer_length == 4


def test_bad_arguments(humanoid_plant):
    plant, humanoid = humanoid_plant
    for kwargs in ({"latency_s": 0.01}, {"sample_period_s": 0.01, "latency_s": 0.015},
                   {"sample_period_s": -1.0}, {"exchange_check_period_s": 0.0}):
        with pytest.raises(ValueError):
            HeadPoseEstimator(plant, humanoid, **kwargs)


def test_exact_camera_in_exact_out(humanoid_plant):
    """With a current frame the estimate is the frame, at any joint positions and support side."""
    plant, humanoid = humanoid_plant
    estimator, context = _make(plant, humanoid)
    q = _joint_trajectory(plant, humanoid)
    frame = RigidTransform(RollPitchYaw(0.1, -0.3, 0.2), [5.9, -0.2, 0.3])
    for t, side in ((0.0, "left"), (0.37, "right"), (1.3, "left")):
        _fix(estimator, context, frame=frame, state=np.r_[q(t), np.zeros(plant.num_velocities())],
             side=side)
        np.testing.assert_allclose(_X_HR(estimator, context).GetAsMatrix4(), frame.GetAsMatrix4(),
                                   rtol=0, atol=1e-12)


def test_before_its_initialization_the_estimate_is_the_frame(humanoid_plant):
    """In the default state (before the initialization event anchors the odometry) the
    estimate is the measured frame, bit for bit, not a pose made of the placeholder anchor.

    Drake computes every initialization update from the context before any applies: the
    VLS controller's initialization event, whose torque drives the plant's first step,
    reads the estimate before the anchor is set. It used to be the frame composed with the
    placeholder anchor (in the walk, the target 6 m from its place): a 1.7 kN m kick for
    bent_knee_paced's first step.
    """
    plant, humanoid = humanoid_plant
    q = _joint_trajectory(plant, humanoid)(0.37)
    frame = RigidTransform(RollPitchYaw(0.1, -0.3, 0.2), [5.9, -0.2, 0.3])
    for kwargs in ({}, {"sample_period_s": 1e-3}, {"sample_period_s": 0.017, "latency_s": 0.017}):
        for side in ("left", "right"):
            estimator, context = _make(plant, humanoid, **kwargs)
            _fix(estimator, context, frame=frame, state=np.r_[q, np.zeros(plant.num_velocities())],
                 side=side)
            np.testing.assert_array_equal(_X_HR(estimator, context).GetAsMatrix4(),
                                          frame.GetAsMatrix4())
            # After the initialization event: the anchored estimate, the frame to rounding.
            estimator.ExecuteInitializationEvents(context)
            np.testing.assert_allclose(_X_HR(estimator, context).GetAsMatrix4(),
                                       frame.GetAsMatrix4(), rtol=0, atol=1e-12)


def test_a_sampled_camera_starts_the_walk_with_the_continuous_torque():
    """The controller's initial torque (the plant's first step) with a sampled camera, with
    and without the estimator, equals the one with the paper's continuous sensor.

    Measured before the fix on bent_knee_paced: |u| = 2465 N m (1 ms camera) and 2478 N m
    (with the estimator) against 94.5 N m, the largest entry 1.7 kN m.
    """
    def initial_actuation(layer):
        diagram, handles = build_walking_diagram(load_scenario_from_string(
            "base: bent_knee_paced\n" + layer))
        simulator = Simulator(diagram)
        root = simulator.get_mutable_context()
        handles.set_initial_state(root)
        simulator.Initialize()
        controller = handles.controller
        return np.array(controller.GetOutputPort("actuation").Eval(
            controller.GetMyContextFromRoot(root)))

    continuous = initial_actuation("")
    assert 50 < np.linalg.norm(continuous) < 200
    np.testing.assert_array_equal(initial_actuation("pose_sensor: {sample_period_s: 0.001}\n"),
                                  continuous)
    for layer in ("pose_sensor: {sample_period_s: 0.001}\npose_estimator: {enabled: true}\n",
                  "pose_sensor: {sample_period_s: 0.017, latency_s: 0.017, "
                  "position_noise_std_m: 0.001, angle_noise_std_rad: 0.002}\n"
                  "pose_estimator: {enabled: true}\n"):
        np.testing.assert_allclose(initial_actuation(layer), continuous, rtol=0, atol=1e-9)


def test_kinematics_use_the_joints_only(humanoid_plant):
    """The floating base's coordinates (and velocities) do not reach the estimate or the odometry."""
    plant, humanoid = humanoid_plant
    estimator, context = _make(plant, humanoid)
    q = standing_positions(plant, humanoid)
    frame = RigidTransform([6.0, 0.0, 0.1])
    _fix(estimator, context, frame=frame, state=np.r_[q, np.zeros(plant.num_velocities())],
         side="left")
    estimator.ExecuteInitializationEvents(context)
    X_OH = estimator.GetOutputPort("X_OH").Eval(context).copy()
    # The odometry frame starts at the support foot: X_OH = X_FH of the left foot.
    expected = _X_FH(plant, "left", q)
    np.testing.assert_allclose(X_OH[9:], expected.translation(), atol=1e-12)
    np.testing.assert_allclose(X_OH[:9].reshape(3, 3), expected.rotation().matrix(), atol=1e-12)
    moved = q.copy()
    for name in ("base_x", "base_z", "base_pitch"):
        moved[plant.GetJointByName(name).position_start()] += 0.7
    v = np.random.default_rng(1).standard_normal(plant.num_velocities())
    estimator.GetInputPort("state").FixValue(context, np.r_[moved, v])
    np.testing.assert_array_equal(estimator.GetOutputPort("X_OH").Eval(context), X_OH)


def test_latency_is_compensated_exactly_while_the_support_foot_is_fixed(humanoid_plant):
    """A 60 Hz-like camera one frame late (17 ms, 17 ms): the estimate is the truth now."""
    plant, humanoid = humanoid_plant
    world = _World(plant, humanoid)
    period = latency = 0.017
    estimator, context = _make(plant, humanoid, sample_period_s=period, latency_s=latency,
                               exchange_check_period_s=0.003, exchange_check_offset_s=0.0005)
    results = _drive(estimator, context, world, period=period, latency=latency, duration=0.3)
    p_est, w_est = _pose_errors([(est, true) for _, est, true, _ in results])
    p_raw, w_raw = _pose_errors([(frame, true) for _, _, true, frame in results])
    assert p_est.max() < 1e-9 and w_est.max() < 1e-10
    # The frame itself is 17-34 ms old: off by centimetres (joints swinging at 0.5-2.5 Hz).
    assert np.sqrt(np.mean(p_raw ** 2)) > 0.05


# A leg exchange (support left -> right) between camera frames 10 ms apart and 20 ms late.
# The joints hold for 3.5 ms from it: the estimator reads the support side at its next
# check (every 3 ms, 0.5 ms offset), and a foot is fixed only while it supports.
EXCHANGE_AT_S, FREEZE_S, EXCHANGE_PERIOD_S, EXCHANGE_LATENCY_S = 0.1035, 0.0035, 0.01, 0.02


def _exchange_walk(plant, humanoid, *, reported: bool):
    """(estimator context, probe results) of the exchange world; reported: the gait state sees it."""
    world = _World(plant, humanoid, exchange_at_s=EXCHANGE_AT_S, freeze_s=FREEZE_S)
    if not reported:
        world.reported_support = lambda t: "left"
    estimator, context = _make(plant, humanoid, sample_period_s=EXCHANGE_PERIOD_S,
                               latency_s=EXCHANGE_LATENCY_S, exchange_check_period_s=0.003,
                               exchange_check_offset_s=0.0005)
    results = _drive(estimator, context, world, period=EXCHANGE_PERIOD_S,
                     latency=EXCHANGE_LATENCY_S, duration=0.25)
    return context, results


def test_leg_exchange_inside_the_latency_is_bridged(humanoid_plant):
    """Frames captured before the exchange still anchor the new support foot, exactly."""
    context, results = _exchange_walk(*humanoid_plant, reported=True)
    settled = EXCHANGE_AT_S + FREEZE_S
    after = [(est, true) for t, est, true, _ in results if t > settled]
    frames_from_before = [t for t, *_ in results
                          if settled < t < EXCHANGE_AT_S + EXCHANGE_LATENCY_S + EXCHANGE_PERIOD_S]
    assert len(frames_from_before) >= 3, "no probe between the exchange and its first frame"
    p, w = _pose_errors(after)
    assert p.max() < 1e-9 and w.max() < 1e-10
    odometry = context.get_discrete_state(0).get_value()
    assert odometry[12] == 0.0  # the odometry anchors the right foot now


def test_a_missed_exchange_is_wrong(humanoid_plant):
    """The same world, but the gait state never reports the exchange: the estimate is off."""
    _, results = _exchange_walk(*humanoid_plant, reported=False)
    p, _ = _pose_errors([(est, true) for t, est, true, _ in results if 0.11 < t < 0.13])
    assert p.max() > 1e-2


def test_a_dropped_frame_keeps_the_last_anchor(humanoid_plant):
    """The sensor repeats its last good frame on a drop: the estimate stays the truth."""
    plant, humanoid = humanoid_plant
    world = _World(plant, humanoid)
    period, latency = 0.01, 0.01
    dropped = {3, 4, 9}
    good = {}

    def frame_of(k, X):
        if k in dropped:
            return good[max(j for j in good if j < k)]
        good[k] = X
        return X

    estimator, context = _make(plant, humanoid, sample_period_s=period, latency_s=latency)
    results = _drive(estimator, context, world, period=period, latency=latency, duration=0.15,
                     frame_of=frame_of)
    p, w = _pose_errors([(est, true) for _, est, true, _ in results])
    assert p.max() < 1e-9 and w.max() < 1e-10


def _noisy(position_std, angle_std):
    """The pose sensor's noise model (position per head axis, rotation vector in the head frame)."""

    def frame_of(k, X):
        rng = np.random.default_rng((7, k))
        R = rotation_from_vector(angle_std * rng.standard_normal(3)).multiply(X.rotation())
        return RigidTransform(R, X.translation() + position_std * rng.standard_normal(3))

    return frame_of


def test_noise_is_not_amplified(humanoid_plant):
    """The estimate carries the camera's noise, rigidly moved: the same rms, to rounding."""
    plant, humanoid = humanoid_plant
    world = _World(plant, humanoid)
    period, latency = 0.01, 0.01
    estimator, context = _make(plant, humanoid, sample_period_s=period, latency_s=latency)
    frame_of = _noisy(0.001, 0.002)
    results = _drive(estimator, context, world, period=period, latency=latency, duration=1.0,
                     frame_of=frame_of, probes=(0.5,))
    p_est, w_est = _pose_errors([(est, true) for _, est, true, _ in results[20:]])
    # The camera's own noise: each frame shown at those probes (captured one period
    # earlier) against the truth at its capture time.
    camera = [(frame_of(k, world.X_HR(k * period)), world.X_HR(k * period)) for k in range(19, 99)]
    p_cam, w_cam = _pose_errors(camera)
    rms = lambda e: float(np.sqrt(np.mean(e ** 2)))  # noqa: E731
    assert 0.9999 < rms(p_est) / rms(p_cam) < 1.0001
    assert 0.9999 < rms(w_est) / rms(w_cam) < 1.0001
    assert rms(p_cam) > 0.0015 and rms(w_cam) > 0.003  # the noise is there (sqrt(3) std)


# Physics of short walks (high_gain: compensated, the default walker until 18 December 2026,
# without the DRM monitor).

def _walk_errors(text, duration_s):
    """(estimate, sensor) position / angle errors against the plant's true X_HR every 3 ms."""
    scenario = load_scenario_from_string("base: high_gain\n" + text)
    diagram, handles = build_walking_diagram(scenario)
    simulator = Simulator(diagram)
    root = simulator.get_mutable_context()
    handles.set_initial_state(root)
    simulator.Initialize()
    plant = handles.plant
    plant_context = plant.GetMyContextFromRoot(root)
    head = plant.GetBodyByName("head")
    X_BH_walk = RigidTransform(scenario.controller.camera_offset_m)
    estimator = handles.extras["pose_estimator"]
    pairs = {"estimator": [], "sensor": []}
    support_flat = []
    t = 0.0
    while t < duration_s - 1e-9:
        t = round(t + 0.003, 9)
        simulator.AdvanceTo(t)
        X_WH = plant.EvalBodyPoseInWorld(plant_context, head).multiply(X_BH_walk)
        truth = X_WH.InvertAndCompose(plant.EvalBodyPoseInWorld(plant_context, handles.target_body))
        for name, system in (("estimator", estimator), ("sensor", handles.pose_sensor)):
            pairs[name].append((RigidTransform(system.GetOutputPort("X_HR").Eval(
                system.GetMyContextFromRoot(root))), truth))
        report = handles.gait_state.GetOutputPort("gait_report").Eval(
            handles.gait_state.GetMyContextFromRoot(root))
        support_flat.append(report.evidence[report.support_side].flat)
    return {name: _pose_errors(p) for name, p in pairs.items()}, np.array(support_flat)


def test_exact_sensor_in_the_walk_passes_through():
    errors, _ = _walk_errors("pose_estimator: {enabled: true}\n", 0.3)
    p, w = errors["estimator"]
    assert p.max() < 1e-12 and w.max() < 1e-12


def test_a_late_60hz_camera_in_the_walk_is_compensated():
    """17 ms frames, 17 ms late: the estimate is far closer to the truth than the raw sensor.

    Measured (1.5 s, two leg exchanges): rms position error 31 mm (estimate) against
    168 mm (sensor), angle 5.2 against 46 mrad; while the support foot has been flat
    since the shown frame's capture (80 % of the samples), 2.0 mm against 165 mm and
    0.36 against 49 mrad. The rest is the support
    foot rocking on its heel or toe, a motion no encoder sees (a 1 mrad rotation of
    the foot moves the target, 6 m ahead, by 6 mm in the head frame).
    """
    errors, flat = _walk_errors(
        "pose_sensor: {sample_period_s: 0.017, latency_s: 0.017}\n"
        "pose_estimator: {enabled: true}\n", 1.5)
    rms = lambda e: float(np.sqrt(np.mean(e ** 2)))  # noqa: E731
    p_est, w_est = errors["estimator"]
    p_raw, w_raw = errors["sensor"]
    assert rms(p_est) < 0.3 * rms(p_raw)
    assert rms(w_est) < 0.3 * rms(w_raw)
    # Settled: the support foot flat since before the shown frame's capture (34 ms, 12 samples).
    settled = np.array([flat[max(0, i - 12):i + 1].all() for i in range(flat.size)])
    assert settled.mean() > 0.5
    assert rms(p_est[settled]) < 0.004 and rms(p_raw[settled]) > 0.1
    assert rms(w_est[settled]) < 0.001 and rms(w_raw[settled]) > 0.02


def test_scenario_keys():
    assert load_scenario("default").pose_estimator.enabled is False
    for text, key in (("pose_estimator: {enable: true}", "pose_estimator.enable"),
                      ("pose_estimator: {enabled: 1}", "pose_estimator.enabled")):
        with pytest.raises(ScenarioError) as info:
            load_scenario_from_string(text)
        assert f"'{key}'" in str(info.value) and "\n" not in str(info.value)


def test_wired_between_sensor_and_controller():
    diagram, handles = build_walking_diagram(load_scenario_from_string(
        "base: high_gain\npose_sensor: {sample_period_s: 0.017, latency_s: 0.017}\n"
        "pose_estimator: {enabled: true}\n"))
    connections = {
        (out_sys.get_name(), out_sys.get_output_port(out_index).get_name(),
         in_sys.get_name(), in_sys.get_input_port(in_index).get_name())
        for (in_sys, in_index), (out_sys, out_index) in diagram.connection_map().items()}
    assert {("pose_sensor", "X_HR", "pose_estimator", "X_HR_measured"),
            ("plant", "state", "pose_estimator", "state"),
            ("gait_state", "gait_vector", "pose_estimator", "gait_vector"),
            ("pose_estimator", "X_HR", "vls_controller", "X_HR")} <= connections
    assert ("pose_sensor", "X_HR", "vls_controller", "X_HR") not in connections
    _, plain = build_walking_diagram(load_scenario("high_gain"))
    assert "pose_estimator" not in plain.extras
