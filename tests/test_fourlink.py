"""models.fourlink: the generated URDF, parameter validation, the loaded
plant's numbers, the paper's constraint, and that the arm simulates."""

import numpy as np
import pytest
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.analysis import Simulator

from models.fourlink import (
    DEFAULT_URDF_PATH,
    FourLinkParams,
    add_fourlink,
    fourlink_urdf,
    link_tip_frames,
    paper_configuration,
)
from test_drm_reference import mass_matrix, tip_positions


def test_committed_urdf_equals_generator_output():
    assert DEFAULT_URDF_PATH.read_text() == fourlink_urdf(FourLinkParams()), (
        "models/fourlink/fourlink.urdf is stale: run "
        "python -c 'from models.fourlink import write_default_urdf; write_default_urdf()'"
    )


def test_committed_urdf_loads_with_parser_and_matches_loader():
    q = paper_configuration(1.0, 2.0)
    Ms = []
    for use_file in (True, False):
        plant = MultibodyPlant(0.0)
        if use_file:
            Parser(plant).AddModels(str(DEFAULT_URDF_PATH))
        else:
            add_fourlink(plant)
        plant.Finalize()
        context = plant.CreateDefaultContext()
        plant.SetPositions(context, q)
        Ms.append(plant.CalcMassMatrix(context))
    np.testing.assert_array_equal(Ms[0], Ms[1])


@pytest.mark.parametrize(
    "kwargs,field",
    [
        (dict(length=-0.3), "length"),
        (dict(length=0.0), "length"),
        (dict(mass=-1.0), "mass"),
        (dict(mass=0.0), "mass"),
        (dict(damping=-2.0), "damping"),
        (dict(com_fraction=1.5), "com_fraction"),
        (dict(com_fraction=-0.1), "com_fraction"),
        (dict(link_inertia=-1e-3), "link_inertia"),
        (dict(link_inertia=0.0, com_fraction=0.0), "link_inertia"),
        (dict(length=float("nan")), "length"),
        (dict(mass="1"), "mass"),
    ],
)
def test_params_validation_names_the_field(kwargs, field):
    with pytest.raises(ValueError, match=rf"FourLinkParams\.{field}") as info:
        FourLinkParams(**kwargs)
    assert "\n" not in str(info.value)


def test_defaults_are_the_paper_values_and_uniform_rod():
    p = FourLinkParams()
    assert (p.length, p.mass, p.damping, p.com_fraction) == (0.3, 1.0, 2.0, 0.5)
    assert p.inertia_about_com == pytest.approx(1.0 * 0.3**2 / 12)
    assert FourLinkParams(link_inertia=0.01).inertia_about_com == 0.01


def test_loaded_plant_numbers():
    params = FourLinkParams(com_fraction=0.25, link_inertia=0.004, damping=1.5)
    plant = MultibodyPlant(0.0)
    model = add_fourlink(plant, params)
    plant.Finalize()
    assert plant.num_positions() == plant.num_velocities() == plant.num_actuators() == 4
    for k in range(1, 5):
        body = plant.GetBodyByName(f"link{k}", model)
        assert body.default_mass() == 1.0
        np.testing.assert_allclose(body.default_com(), [0.25 * 0.3, 0.0, 0.0])
        I_com = body.default_spatial_inertia().Shift(body.default_com()).CalcRotationalInertia()
        assert I_com.get_moments()[2] == pytest.approx(0.004, rel=1e-12)  # about z, at the COM
        assert plant.GetJointByName(f"joint{k}", model).default_damping() == 1.5
        np.testing.assert_array_equal(plant.GetJointByName(f"joint{k}", model).revolute_axis(), [0, 0, 1])
    context = plant.CreateDefaultContext()
    q = np.array([0.3, -0.8, 1.9, 0.4])
    plant.SetPositions(context, q)
    np.testing.assert_allclose(plant.CalcMassMatrix(context), mass_matrix(q, 0.3, 1.0, 0.25, 0.004), rtol=1e-12, atol=1e-14)


def test_paper_constraint_keeps_link2_tip_and_hand_on_y0():
    plant = MultibodyPlant(0.0)
    model = add_fourlink(plant)
    plant.Finalize()
    context = plant.CreateDefaultContext()
    tips = link_tip_frames(plant, model)
    for q2, q4 in [(0.3, 2.9), (1.6, 1.6), (2.8, 0.1)]:
        q = paper_configuration(q2, q4)
        np.testing.assert_allclose(q, [-q2 / 2, q2, -(q2 + q4) / 2, q4])
        plant.SetPositions(context, q)
        for k, (frame, p) in enumerate(tips, start=1):
            p_W = plant.CalcPointsPositions(context, frame, p.reshape(3, 1), plant.world_frame()).ravel()
            np.testing.assert_allclose(p_W[:2], tip_positions(q, 0.3)[k - 1], atol=1e-14)
            if k in (2, 4):
                assert abs(p_W[1]) < 1e-14
    assert paper_configuration(np.zeros((3, 2)), np.ones((3, 2))).shape == (3, 2, 4)


def test_arm_simulates_and_damping_dissipates_energy():
    # Discrete plant, zero torque, gravity normal to the plane: the kinetic
    # energy can only decrease (joint damping), and the plane is kept.
    plant = MultibodyPlant(time_step=1e-3)
    add_fourlink(plant)
    plant.Finalize()
    simulator = Simulator(plant)
    context = simulator.get_mutable_context()
    plant.get_actuation_input_port().FixValue(context, np.zeros(4))
    plant.SetPositions(context, paper_configuration(1.0, 1.0))
    plant.SetVelocities(context, [2.0, -1.0, 0.5, 3.0])
    energies = []
    for t in np.arange(0.05, 0.55, 0.05):
        simulator.AdvanceTo(t)
        energies.append(plant.EvalKineticEnergy(context))
    assert all(b < a for a, b in zip(energies, energies[1:]))
    assert energies[-1] < 0.5 * energies[0]
