"""The base class of this project's LeafSystems: Drake's LeafSystem, minus one lookup.

Drake asks every system for its witness functions at each simulator step,
through pybind11, which looks for a Python override of the C++ virtual
``DoGetWitnessFunctions``. pydrake's ``LeafSystem`` has no Python attribute of
that name, so for a Python system the lookup is a failing ``getattr`` at every
step (about 3 us per system and step; 4 steps per 3 ms control cycle in the
walk). A C++ (builtin) function under that name makes pybind11 record "not
overridden" once and use Drake's default (no witness functions), exactly as
before; it is never called. ``tests/test_walk.py`` checks both.
"""

from pydrake.systems.framework import LeafSystem


class ProjectLeafSystem(LeafSystem):
    """A pydrake LeafSystem without the per-step witness-override lookup (see module doc)."""

    DoGetWitnessFunctions = len


__all__ = ["ProjectLeafSystem"]
