"""The base class of this project's LeafSystems: Drake's LeafSystem, saying it has no witness functions.

Drake asks every system for its witness functions at each simulator step.
For a Python system, pydrake's trampoline looks up a Python override of
``DoGetWitnessFunctions``; pydrake's ``LeafSystem`` has none, so without one
the lookup is a failing attribute lookup (an AttributeError raised and
caught) at every step, for every Python system. ``ProjectLeafSystem``
overrides it the public way pydrake documents (``DoGetWitnessFunctions(self,
context)`` returns a list of ``WitnessFunction``): an empty list, which is
exactly Drake's default (no witness functions). The Simulator asks again
after every unrestricted update (no system of the walk makes one since the
gait-state system's update became a discrete one; an unrestricted update of any
system still makes it ask them all). ``tests/test_leaf_system.py`` checks, on the
installed Drake, that the override is what the Simulator asks and that a
subclass's witness function is honoured.

(An earlier version set ``DoGetWitnessFunctions = len``, a builtin that the
pybind11 of Drake 1.51.1 took for "not overridden" and never called; the
pybind11 of Drake 1.58.0 calls it with the context, and it fails. Measured
with benchmarks/bench_walk.py, the public override costs about 3 % of the
walk's time more than that trick, and less than no override: docs/versions.md.)
"""

from pydrake.systems.framework import LeafSystem


class ProjectLeafSystem(LeafSystem):
    """A pydrake LeafSystem with no witness functions (see the module doc)."""

    def DoGetWitnessFunctions(self, context):
        """No witness functions (Drake's default), without a failing lookup per step."""
        return []


__all__ = ["ProjectLeafSystem"]
