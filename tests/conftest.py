"""Fixtures shared by the controller tests."""

import pytest

from pydrake.multibody.plant import MultibodyPlant

from models.humanoid import add_humanoid
from systems.support_rooted import SupportRootedDynamics


@pytest.fixture(scope="module")
def free_model():
    """(plant, humanoid, support-rooted dynamics): the free-floating humanoid alone, finalized."""
    plant = MultibodyPlant(time_step=1e-3)
    humanoid = add_humanoid(plant)
    plant.Finalize()
    return plant, humanoid, SupportRootedDynamics(plant, humanoid)
