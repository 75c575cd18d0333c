"""Head-camera pose sensor of Visual Lifting Stabilization (paper eq. 30).

The paper's robot measures, by visual servoing, the pose of a fixed target
object Sigma_R in its head frame Sigma_H, H_T_R. The paper does not process
images: it assumes the true H_T_R is measured. :class:`HeadPoseSensor` does
that from the plant's body poses, exactly by default, and can add the
imperfections of a real camera pipeline, each off by default:

- a sample period (zero-order hold of each sample),
- a latency of a whole number of sample periods (a ring buffer in discrete
  state),
- Gaussian noise on the position (per head-frame axis) and on the orientation
  (a rotation vector applied in the head frame),
- dropped frames (the last good measurement is repeated).

Noise and drops for sample k are drawn from ``numpy.random.default_rng((seed, k))``,
so a run is deterministic given the seed and independent of how the
simulator is stepped.
"""

import numpy as np

from pydrake.common.eigen_geometry import AngleAxis
from pydrake.common.value import AbstractValue, Value
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.tree import BodyIndex
from pydrake.systems.framework import ValueProducer

from systems.leaf_system import ProjectLeafSystem
from systems.transforms import transform

# One measurement stored in discrete state: R_HR row-major (9) then p_HR (3).
_SLOT = 12


def pack_pose(X: RigidTransform) -> np.ndarray:
    """A pose as 12 numbers: R row-major (9), then p (3)."""
    return np.concatenate([X.rotation().matrix().reshape(9), X.translation()])


def unpack_pose(slot: np.ndarray) -> RigidTransform:
    """The pose of 12 numbers written by pack_pose."""
    R = RotationMatrix(np.asarray(slot[:9]).reshape(3, 3))
    return RigidTransform(R, np.asarray(slot[9:12]))


def rotation_from_vector(rotation_vector: np.ndarray) -> RotationMatrix:
    """Rotation matrix of a rotation vector (axis * angle) [rad]."""
    w = np.asarray(rotation_vector, dtype=float)
    angle = float(np.linalg.norm(w))
    if angle < 1e-15:
        return RotationMatrix()
    return RotationMatrix(AngleAxis(angle, w / angle))


class HeadPoseSensor(ProjectLeafSystem):
    """Measures the target's pose in the head camera frame, X_HR (paper H_T_R).

    Input ports:
      - ``state``: the plant's state [q; v] (``plant.get_state_output_port()``),
        size ``plant.num_multibody_states()``. The head and target poses are
        the plant's forward kinematics of it, evaluated in a plant context
        held in a cache entry of the sensor's own Context (as Drake's
        InverseDynamics keeps its plant context), filled once per new state:
        two body poses, not the plant's whole ``body_poses`` list (whose
        conversion to Python costs more than the kinematics).

    Output ports:
      - ``X_HR``: abstract RigidTransform, the pose of the target frame R in
        the camera frame H [m, rad]. H is the head body frame shifted by
        ``X_BH`` (default identity: the neck, origin of the paper's link 18).

    With ``sample_period_s == 0`` the output is the exact pose, computed on
    demand (direct feedthrough). Otherwise the sensor samples periodically
    (first sample at t = 0, from an initialization event that fills the ring
    buffer with the true pose) and outputs the sample taken ``latency_s``
    earlier.

    Before that initialization event has applied (a Context's default state,
    and the whole of the Simulator's initialization: Drake computes every
    system's initialization update from the same context before it applies
    any, so a downstream system's initialization event, such as the VLS
    controller's, which computes the torque of the plant's first step, reads
    this output before the fill), the sampled output is the exact pose, the
    value the fill writes: the sensor never outputs an empty buffer. State:
    the ring buffer (12 numbers per sample: R_HR row-major, p_HR [m]) and a
    flag, 1 once the buffer holds samples.
    """


    def __init__(self, *, plant, head_body_index, target_body_index, X_BH=None,
                 sample_period_s=0.0, latency_s=0.0, position_noise_std_m=0.0,
                 angle_noise_std_rad=0.0, drop_probability=0.0, seed=0):
        super().__init__()
        if sample_period_s < 0 or latency_s < 0:
            raise ValueError("sample_period_s and latency_s must be >= 0")
        if latency_s > 0 and sample_period_s == 0:
            raise ValueError("latency_s > 0 needs sample_period_s > 0")
        noisy = position_noise_std_m > 0 or angle_noise_std_rad > 0 or drop_probability > 0
        if noisy and sample_period_s == 0:
            raise ValueError("noise or dropped frames need sample_period_s > 0")
        if not 0 <= drop_probability < 1:
            raise ValueError("drop_probability must be in [0, 1)")
        self._plant = plant
        self._head_body = plant.get_body(BodyIndex(int(head_body_index)))
        self._target_body = plant.get_body(BodyIndex(int(target_body_index)))
        self._X_BH = RigidTransform() if X_BH is None else RigidTransform(X_BH)
        self._period = float(sample_period_s)
        self._position_std = float(position_noise_std_m)
        self._angle_std = float(angle_noise_std_rad)
        self._drop_probability = float(drop_probability)
        self._seed = int(seed)

        self._state_input = self.DeclareVectorInputPort(
            name="state", size=plant.num_multibody_states())
        # The plant context of the sensor's kinematics: a cache entry, valid
        # while the state input is unchanged.
        plant_context_model = Value(plant.CreateDefaultContext())
        state_input = self._state_input

        def set_plant_context(context, value):
            plant.SetPositionsAndVelocities(value.get_mutable_value(), state_input.Eval(context))

        self._plant_context_cache = self.DeclareCacheEntry(
            description="plant_context",
            value_producer=ValueProducer(allocate=plant_context_model.Clone, calc=set_plant_context),
            prerequisites_of_calc={self.input_port_ticket(self._state_input.get_index())})

        if self._period == 0.0:
            self._buffer_length = 0
            self._X_HR_output = self.DeclareAbstractOutputPort(
                name="X_HR", alloc=lambda: AbstractValue.Make(RigidTransform()),
                calc=self._CalcExact)
            return

        ratio = latency_s / self._period
        if abs(ratio - round(ratio)) > 1e-6:
            raise ValueError("latency_s must be a whole number of sample periods")
        # Slot 0 is the oldest sample (latency_s old), the last slot the newest.
        self._buffer_length = int(round(ratio)) + 1
        initial = np.tile(pack_pose(RigidTransform()), self._buffer_length)
        self._buffer_state = self.DeclareDiscreteState(initial)
        # 0 until the initialization event fills the buffer: the output is
        # then the exact pose (the fill's value), not the placeholder above.
        self._filled_state = self.DeclareDiscreteState([0.0])
        self.DeclarePeriodicDiscreteUpdateEvent(
            period_sec=self._period, offset_sec=0.0, update=self._Sample)
        self.DeclareInitializationDiscreteUpdateEvent(update=self._Fill)
        self._X_HR_output = self.DeclareAbstractOutputPort(
            name="X_HR", alloc=lambda: AbstractValue.Make(RigidTransform()),
            calc=self._CalcSampled, prerequisites_of_calc={
                self.xd_ticket(), self.input_port_ticket(self._state_input.get_index())})

    @property
    def buffer_length(self) -> int:
        """Number of samples held (latency / period + 1; 0 in exact mode)."""
        return self._buffer_length

    def _true_X_HR(self, context) -> RigidTransform:
        plant_context = self._plant_context_cache.Eval(context)
        X_WB = self._plant.EvalBodyPoseInWorld(plant_context, self._head_body)
        X_WR = self._plant.EvalBodyPoseInWorld(plant_context, self._target_body)
        X_WH = transform(X_WB, self._X_BH)
        return transform(X_WH.inverse(), X_WR)

    def _CalcExact(self, context, output):
        output.set_value(self._true_X_HR(context))

    def _CalcSampled(self, context, output):
        if context.get_discrete_state(self._filled_state)[0] == 0.0:
            output.set_value(self._true_X_HR(context))  # before the fill: its value
            return
        buffer = context.get_discrete_state(self._buffer_state).get_value()
        output.set_value(unpack_pose(buffer[0:_SLOT]))

    def _Fill(self, context, discrete_state):
        sample = pack_pose(self._true_X_HR(context))
        discrete_state.get_mutable_vector(self._buffer_state).SetFromVector(
            np.tile(sample, self._buffer_length))
        discrete_state.get_mutable_vector(self._filled_state).SetAtIndex(0, 1.0)

    def _Sample(self, context, discrete_state):
        buffer = np.array(context.get_discrete_state(self._buffer_state).get_value())
        k = int(round(context.get_time() / self._period))
        rng = np.random.default_rng((self._seed, k))
        dropped = self._drop_probability > 0 and rng.random() < self._drop_probability
        if dropped:
            sample = buffer[-_SLOT:].copy()  # hold the last good measurement
        else:
            X_HR = self._true_X_HR(context)
            p = X_HR.translation() + self._position_std * rng.standard_normal(3)
            R = X_HR.rotation()
            if self._angle_std > 0:
                R = rotation_from_vector(self._angle_std * rng.standard_normal(3)).multiply(R)
            sample = pack_pose(RigidTransform(R, p))
        shifted = np.concatenate([buffer[_SLOT:], sample])
        discrete_state.get_mutable_vector(self._buffer_state).SetFromVector(shifted)


def rotation_vector(R: RotationMatrix) -> np.ndarray:
    """Rotation vector (axis * angle) of a rotation matrix [rad]."""
    aa = R.ToAngleAxis()
    return aa.axis() * aa.angle()


__all__ = ["HeadPoseSensor", "pack_pose", "rotation_from_vector", "rotation_vector", "unpack_pose"]
