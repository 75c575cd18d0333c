"""Head-camera pose estimator: H_T_R between camera frames and across the latency.

A real camera (systems/pose_sensor.py with a sample period and a latency)
delivers the target's pose in the head camera frame, X_HR (the paper's
H_T_R, eq. 30), a few times per control period and late by the pipeline's
latency. :class:`HeadPoseEstimator` sits between the sensor and the VLS
controller and predicts X_HR *now* from the joint encoders, re-anchored by
every camera frame.

The model: leg odometry from the support foot
---------------------------------------------
While the support foot F lies flat and sticks on the ground, its pose in the
world, hence relative to the fixed target R, is constant; the head's pose
relative to F is forward kinematics of the joint positions, X_FH(q). The
estimator keeps an odometry frame O (an arbitrary fixed frame) and the
support foot's pose in it, X_OF (discrete state), so that

    X_OH(t) = X_OF * X_FH(q(t))

is the head's pose in O at any time. At a leg exchange (the gait-state
system's support side changes) the new support foot F' is anchored through
the kinematics of that instant, X_OF' = X_OF * X_FF'(q), so that X_OH is
continuous through the exchange and any number of exchanges.

Each camera frame is old by the latency: captured at t_c = t - latency. The
estimator samples X_OH at the camera's own capture times (the same period
and zero offset as the sensor, so the two update together) and keeps the
last latency / period + 1 samples in a ring buffer, as the sensor keeps its
frames. A frame X_HR_meas(t_c) then gives the target's pose in O,

    X_OR = X_OH(t_c) * X_HR_meas(t_c),

which is constant as long as the odometry is exact; the estimate now is

    X_HR(t) = X_OH(t)^-1 * X_OR = X_FH(q(t))^-1 * X_OF^-1 * X_OR,

i.e. the support foot's anchor in the target frame, X_RF = X_OR^-1 X_OF,
estimated from the delayed frame and the joint positions at the frame's
capture time, and the prediction X_HR(t) = f(X_RF, q(t)).

Every frame re-anchors fully: the estimate carries exactly the camera's
noise, moved by a rigid transform (not amplified, not filtered).

Dropped frames: the sensor repeats its last good frame bit for bit; a frame
equal to the previous one is taken as a repeat and does not re-anchor (the
odometry carries on from the last good frame).

What the estimator knows
------------------------
- the camera frames (input ``X_HR_measured``), the sensor's sample period and
  latency (constructor; the builder passes the sensor's own), and the camera
  offset X_BH on the head body;
- the joint encoders: the humanoid's joint positions, read from the plant's
  state port. The floating base's coordinates (base_x, base_z, base_pitch:
  the paper's foot-to-ground angle q1 among them) are set to zero before any
  kinematics, and only relative poses of humanoid bodies are used: nothing
  of the base's truth reaches the estimate except through the camera;
- the support side, from the gait-state system's ``gait_vector`` output
  (systems/gait_state.py; its second entry is 1 when the left foot supports).

Assumptions (where the estimate is not exact)
---------------------------------------------
- The support foot does not move between a frame's capture and now. While it
  pivots on its toe (the paper's q1, states II, IV, VI) or slides, the foot
  moves and no encoder measures it: the estimate errs by that motion since
  the frame's capture, and the next frame removes it.
- The gait-state system reports an exchange at its own update (every 3 ms by
  default); the estimator checks the support side at that period and offset
  (constructor), so it re-anchors within one gait update of the exchange.
- With an exact, continuous sensor (``sample_period_s`` 0) the frame is
  current: X_OH(t_c) = X_OH(t) and the estimate is the measurement (to
  rounding).

Ports
-----
Input ports:
  - ``X_HR_measured``: abstract RigidTransform, the camera's frame, the
    target's pose in the camera frame H [m, rad] (the pose sensor's ``X_HR``).
  - ``state``: the plant's state [q; v] (plant.get_state_output_port());
    only the humanoid's joint positions [rad, m] are read.
  - ``gait_vector``: the gait-state system's ``gait_vector`` (5 numbers;
    entry 1 is support_is_left).

Output ports:
  - ``X_HR``: abstract RigidTransform, the estimated pose of the target frame
    R in the camera frame H now [m, rad] (to the controller's ``X_HR``).
  - ``X_OH``: the head camera's pose in the odometry frame now, as 12 numbers
    (R_OH row-major, then p_OH [m]): the leg odometry alone, for logs.

State (discrete, in the Context): the odometry anchor (X_OF, support side);
with a sampled camera also the ring buffer of X_OH at the capture times and
the last frame's correction (X_OR, the frame it came from); and a flag, 1 once
the initialization event has anchored the odometry.

Before that initialization event has applied (a Context's default state, and
the whole of the Simulator's initialization: Drake computes every system's
initialization update from the same context before it applies any, so the
VLS controller's initialization event, which computes the torque of the
plant's first step, reads this output before the anchor is set), the
estimate is the measured frame itself, which is what the anchored estimate
is at that instant (X_OH(t_c) = X_OH(t)), and not a pose computed from the
placeholder anchor.
"""

import numpy as np

from pydrake.common.value import AbstractValue, Value
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.systems.framework import ValueProducer

from models.humanoid import BASE_JOINT_NAMES
from systems.leaf_system import ProjectLeafSystem
from systems.pose_sensor import pack_pose, unpack_pose
from systems.transforms import transform

# One pose in discrete state (pack_pose): R row-major (9) then p (3).
_SLOT = 12
# Index of support_is_left in the gait-state system's gait_vector.
_SUPPORT_IS_LEFT = 1


def _side(support_is_left: float) -> str:
    return "left" if support_is_left > 0.5 else "right"


class HeadPoseEstimator(ProjectLeafSystem):
    """Predicts X_HR (paper H_T_R) now from the joint encoders, re-anchored by each camera frame.

    See the module docstring for the model, what the estimator knows and its
    assumptions. Input ports ``X_HR_measured`` (abstract RigidTransform [m,
    rad]), ``state`` (plant [q; v]; joint positions only), ``gait_vector`` (5);
    output ports ``X_HR`` (abstract RigidTransform [m, rad]) and ``X_OH``
    (12: R_OH row-major, p_OH [m]).

    plant, humanoid: the walking plant (finalized) and its HumanoidModel.
    X_BH: the camera frame on the head body (the sensor's X_BH).
    sample_period_s, latency_s: the sensor's (0, 0: an exact, continuous camera).
    exchange_check_period_s, exchange_check_offset_s: when the support side is
    read (the gait-state system's update period and offset).
    """

    def __init__(self, plant, humanoid, *, X_BH=None, sample_period_s=0.0, latency_s=0.0,
                 exchange_check_period_s=3.0e-3, exchange_check_offset_s=0.0):
        super().__init__()
        if sample_period_s < 0 or latency_s < 0:
            raise ValueError("sample_period_s and latency_s must be >= 0")
        if latency_s > 0 and sample_period_s == 0:
            raise ValueError("latency_s > 0 needs sample_period_s > 0")
        if exchange_check_period_s <= 0 or exchange_check_offset_s < 0:
            raise ValueError("exchange_check_period_s must be > 0 and the offset >= 0")
        self._plant = plant
        instance = humanoid.model_instance
        self._foot_frames = {side: plant.GetBodyByName(f"{side}_foot", instance).body_frame()
                             for side in ("left", "right")}
        self._head_frame = plant.GetBodyByName("head", instance).body_frame()
        self._X_BH = RigidTransform() if X_BH is None else RigidTransform(X_BH)
        self._period = float(sample_period_s)
        # Position indices of the floating base: zeroed before any kinematics.
        self._base_positions = np.array(
            [plant.GetJointByName(name, instance).position_start() for name in BASE_JOINT_NAMES])

        self._X_HR_measured_input = self.DeclareAbstractInputPort(
            name="X_HR_measured", model_value=AbstractValue.Make(RigidTransform()))
        self._state_input = self.DeclareVectorInputPort(
            name="state", size=plant.num_multibody_states())
        self._gait_vector_input = self.DeclareVectorInputPort(name="gait_vector", size=5)

        # The plant context of the encoders' kinematics: a cache entry of this
        # system's Context, filled from the state input's joint positions
        # (base coordinates zeroed), as Drake's InverseDynamics does.
        plant_context_model = Value(plant.CreateDefaultContext())
        nq = plant.num_positions()

        def set_plant_context(context, value):
            q = np.array(self._state_input.Eval(context)[:nq])
            q[self._base_positions] = 0.0
            plant.SetPositions(value.get_mutable_value(), q)

        self._plant_context_cache = self.DeclareCacheEntry(
            description="encoder_plant_context",
            value_producer=ValueProducer(allocate=plant_context_model.Clone,
                                         calc=set_plant_context),
            prerequisites_of_calc={self.input_port_ticket(self._state_input.get_index())})

        # Odometry anchor: X_OF of the support foot (12), support_is_left (1).
        self._odometry_state = self.DeclareDiscreteState(
            np.concatenate([pack_pose(RigidTransform()), [0.0]]))
        self.DeclareInitializationDiscreteUpdateEvent(update=self._Initialize)
        self.DeclarePeriodicDiscreteUpdateEvent(
            period_sec=exchange_check_period_s, offset_sec=exchange_check_offset_s,
            update=self._CheckExchange)

        # 0 until _Initialize has anchored the odometry (and filled the ring).
        self._initialized_state = self.DeclareDiscreteState([0.0])

        if self._period > 0.0:
            ratio = latency_s / self._period
            if abs(ratio - round(ratio)) > 1e-6:
                raise ValueError("latency_s must be a whole number of sample periods")
            # Slot 0: X_OH at the capture time of the frame the sensor outputs.
            self._buffer_length = int(round(ratio)) + 1
            self._ring_state = self.DeclareDiscreteState(
                np.tile(pack_pose(RigidTransform()), self._buffer_length))
            # X_OR (12), the frame it came from (12), has_correction (1).
            self._correction_state = self.DeclareDiscreteState(np.zeros(2 * _SLOT + 1))
            self.DeclarePeriodicDiscreteUpdateEvent(
                period_sec=self._period, offset_sec=0.0, update=self._Sample)
        else:
            self._buffer_length = 0

        self.DeclareAbstractOutputPort(
            name="X_HR", alloc=lambda: AbstractValue.Make(RigidTransform()), calc=self._CalcX_HR)
        self.DeclareVectorOutputPort(name="X_OH", size=_SLOT, calc=self._CalcX_OH)

    @property
    def buffer_length(self) -> int:
        """Samples of X_OH held (latency / period + 1; 0 with an exact camera)."""
        return self._buffer_length

    # Kinematics of the encoders.
    def _X_FH(self, context, side: str) -> RigidTransform:
        plant_context = self._plant_context_cache.Eval(context)
        X_FB = self._plant.CalcRelativeTransform(
            plant_context, self._foot_frames[side], self._head_frame)
        return transform(X_FB, self._X_BH)

    def _odometry(self, context) -> tuple[RigidTransform, str]:
        value = context.get_discrete_state(self._odometry_state).get_value()
        return unpack_pose(value), _side(value[_SLOT])

    def _X_OH_now(self, context) -> RigidTransform:
        X_OF, side = self._odometry(context)
        return transform(X_OF, self._X_FH(context, side))

    # Events.
    def _Initialize(self, context, discrete_state):
        support_is_left = 1.0 if self._gait_vector_input.Eval(context)[_SUPPORT_IS_LEFT] > 0.5 else 0.0
        discrete_state.get_mutable_vector(self._odometry_state).SetFromVector(
            np.concatenate([pack_pose(RigidTransform()), [support_is_left]]))
        discrete_state.get_mutable_vector(self._initialized_state).SetAtIndex(0, 1.0)
        if self._buffer_length:
            X_OH = self._X_FH(context, _side(support_is_left))  # X_OF = identity
            discrete_state.get_mutable_vector(self._ring_state).SetFromVector(
                np.tile(pack_pose(X_OH), self._buffer_length))
            discrete_state.get_mutable_vector(self._correction_state).SetFromVector(
                np.zeros(2 * _SLOT + 1))

    def _CheckExchange(self, context, discrete_state):
        X_OF, side = self._odometry(context)
        new_side = _side(self._gait_vector_input.Eval(context)[_SUPPORT_IS_LEFT])
        if new_side == side:
            return
        # Anchor the new support foot through the kinematics of this instant.
        plant_context = self._plant_context_cache.Eval(context)
        X_FFnew = self._plant.CalcRelativeTransform(
            plant_context, self._foot_frames[side], self._foot_frames[new_side])
        discrete_state.get_mutable_vector(self._odometry_state).SetFromVector(
            np.concatenate([pack_pose(transform(X_OF, X_FFnew)), [1.0 if new_side == "left" else 0.0]]))

    def _correction(self, context, frame: RigidTransform, X_OH_capture: RigidTransform):
        """X_OR from the frame and the odometry at its capture, and whether the frame was new."""
        stored = context.get_discrete_state(self._correction_state).get_value()
        if stored[2 * _SLOT] > 0.5 and np.array_equal(pack_pose(frame), stored[_SLOT:2 * _SLOT]):
            return unpack_pose(stored[:_SLOT]), False  # a repeated (dropped) frame
        return transform(X_OH_capture, frame), True

    def _Sample(self, context, discrete_state):
        # Simultaneous with the sensor's sample: the frame seen here is the one
        # whose capture time is ring slot 0 (both before this update).
        ring = np.array(context.get_discrete_state(self._ring_state).get_value())
        frame = self._X_HR_measured_input.Eval(context)
        X_OR, new = self._correction(context, frame, unpack_pose(ring[:_SLOT]))
        if new:
            discrete_state.get_mutable_vector(self._correction_state).SetFromVector(
                np.concatenate([pack_pose(X_OR), pack_pose(frame), [1.0]]))
        shifted = np.concatenate([ring[_SLOT:], pack_pose(self._X_OH_now(context))])
        discrete_state.get_mutable_vector(self._ring_state).SetFromVector(shifted)

    # Outputs.
    def _CalcX_HR(self, context, output):
        frame = self._X_HR_measured_input.Eval(context)
        if context.get_discrete_state(self._initialized_state)[0] == 0.0:
            output.set_value(frame)  # not yet anchored: the frame is the estimate
            return
        X_OH = self._X_OH_now(context)
        if self._buffer_length == 0:
            X_OR = transform(X_OH, frame)  # the frame is current
        else:
            ring = context.get_discrete_state(self._ring_state).get_value()
            X_OR, _ = self._correction(context, frame, unpack_pose(ring[:_SLOT]))
        output.set_value(X_OH.InvertAndCompose(X_OR))

    def _CalcX_OH(self, context, output):
        output.SetFromVector(pack_pose(self._X_OH_now(context)))


__all__ = ["HeadPoseEstimator"]
