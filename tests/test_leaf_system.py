"""ProjectLeafSystem: no witness functions, through pydrake's public override.

A system alone, simulated: the override is what Drake consults at each step
(it is called, and a subclass's witness function is honoured), and the
project's systems report none.
"""

import pytest

from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import WitnessFunctionDirection

from systems.leaf_system import ProjectLeafSystem


class _CountingSystem(ProjectLeafSystem):
    """A 1 ms periodic unrestricted update (x <- x + 1) that counts the witness queries.

    Drake's Simulator asks for the witness functions again after each
    unrestricted update (as the gait-state system makes).
    """

    def __init__(self):
        super().__init__()
        self.queries = 0
        self.DeclareDiscreteState(1)
        self.DeclarePeriodicUnrestrictedUpdateEvent(1e-3, 0.0, self._update)

    def _update(self, context, state):
        state.get_mutable_discrete_state().get_mutable_vector().SetAtIndex(
            0, context.get_discrete_state_vector()[0] + 1.0)

    def DoGetWitnessFunctions(self, context):
        self.queries += 1
        return super().DoGetWitnessFunctions(context)


class _FallingValue(ProjectLeafSystem):
    """x' = -1 from x(0) = 1, with a witness function on x (zero at t = 1 s)."""

    def __init__(self):
        super().__init__()
        self.DeclareContinuousState(1)
        self.crossings = []
        self._witness = self.MakeWitnessFunction(
            "x_crosses_zero", WitnessFunctionDirection.kPositiveThenNonPositive,
            lambda context: context.get_continuous_state_vector()[0],
            self._on_crossing_event())

    def _on_crossing_event(self):
        from pydrake.systems.framework import PublishEvent
        return PublishEvent(lambda context, event: self.crossings.append(context.get_time()))

    def DoCalcTimeDerivatives(self, context, derivatives):
        derivatives.get_mutable_vector().SetAtIndex(0, -1.0)

    def DoGetWitnessFunctions(self, context):
        return [self._witness]


def test_project_leaf_system_has_no_witness_functions_and_is_asked_each_step():
    system = _CountingSystem()
    simulator = Simulator(system)
    context = simulator.get_mutable_context()
    assert system.GetWitnessFunctions(context) == []
    queries_before = system.queries
    simulator.AdvanceTo(0.010)
    # The updates at t = 0, 1, ..., 9 ms (the one at 10 ms is the next
    # step's); the simulator asks the override again after each of them.
    assert context.get_discrete_state_vector()[0] == 10.0
    assert system.queries - queries_before >= 10


def test_subclass_witness_function_is_honoured():
    """The override is the one Drake uses: a subclass returning a witness
    function has its crossing localized (x = 1 - t is zero at t = 1 s)."""
    system = _FallingValue()
    simulator = Simulator(system)
    context = simulator.get_mutable_context()
    context.SetContinuousState([1.0])
    context.SetAccuracy(1e-8)  # witness isolation needs an accuracy
    simulator.AdvanceTo(1.5)
    assert len(system.crossings) == 1
    assert system.crossings[0] == pytest.approx(1.0, abs=1e-6)
    assert context.get_continuous_state_vector()[0] == pytest.approx(-0.5, abs=1e-9)
