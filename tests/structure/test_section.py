"""Sectional models: the one-node modal form (identity shapes, output point "section") and the checks."""
import numpy as np
import pytest

from buffet.structure.grids import wind_grid
from buffet.structure.section import SectionModel

# IABSE TG3.1 step 1.1a (reference/iabse-tg31/step-1.1a-section-2dof-flatplate.json)
MASS = [22740.0, 2.47e6]
STIFFNESS = [8977.39216323088, 7536093.564553846]
FREQUENCY = [0.1, 0.278]


def test_stiffness_and_frequency_are_the_same_section():
    """The benchmark lists both; k = m (2 pi f)^2 links them (to the 15 digits it gives)."""
    from_f = SectionModel(("z", "theta"), MASS, FREQUENCY, [0.003, 0.003])
    from_k = SectionModel(("z", "theta"), MASS, damping_ratio=[0.003, 0.003], stiffness=STIFFNESS)
    np.testing.assert_allclose(from_f.stiffness, STIFFNESS, rtol=1e-12)
    np.testing.assert_allclose(from_k.frequency_Hz, FREQUENCY, rtol=1e-12)


def test_as_modal_is_one_node_with_identity_shapes():
    section = SectionModel(("y", "z", "theta"), [1.0, 2.0, 3.0], [0.05, 0.1, 0.3], [0.0, 0.01, 0.02])
    model = section.as_modal()
    assert model.nodes.shape == (1, 3)
    np.testing.assert_array_equal(model.shapes[0], np.eye(3))
    assert dict(model.outputs) == {"section": 0}
    assert model.output_keys == ("section.y", "section.z", "section.theta")
    np.testing.assert_allclose(model.modal_stiffness, section.stiffness, rtol=1e-14)
    np.testing.assert_allclose(model.modal_damping, 2 * section.damping_ratio * 2 * np.pi * section.frequency_Hz
                               * section.mass, rtol=1e-14)
    grid = wind_grid(model)
    np.testing.assert_array_equal(grid.weights, [1.0])


def test_two_dof_section_has_zero_lateral_row():
    model = SectionModel(("z", "theta"), MASS, FREQUENCY, [0.003, 0.003]).as_modal()
    np.testing.assert_array_equal(model.shapes[0], [[0, 0], [1, 0], [0, 1]])
    np.testing.assert_array_equal(model.output_matrix(["section.theta", "section.z"]), [[0, 1], [1, 0]])
    with pytest.raises(ValueError, match="section.y"):
        model.output_matrix(["section.y"])


@pytest.mark.parametrize("kwargs, message", [
    (dict(dofs=("theta", "z"), mass=MASS, frequency_Hz=FREQUENCY, damping_ratio=[0, 0]), "dofs"),
    (dict(dofs=("z", "theta"), mass=[-1.0, 1.0], frequency_Hz=FREQUENCY, damping_ratio=[0, 0]), r"mass\[0\]"),
    (dict(dofs=("z", "theta"), mass=MASS, frequency_Hz=FREQUENCY, damping_ratio=[0, 1.0]),
     r"damping_ratio\[1\].*\[0, 1\)"),
    (dict(dofs=("z", "theta"), mass=MASS, damping_ratio=[0, 0]), "exactly one"),
    (dict(dofs=("z", "theta"), mass=MASS, frequency_Hz=FREQUENCY, damping_ratio=[0, 0], stiffness=STIFFNESS),
     "exactly one"),
    (dict(dofs=("z", "theta"), mass=MASS, frequency_Hz=[0.1], damping_ratio=[0, 0]), "shape"),
    (dict(dofs=("z", "theta"), mass=[np.nan, 1.0], frequency_Hz=FREQUENCY, damping_ratio=[0, 0]), "finite"),
])
def test_bad_sections_are_refused(kwargs, message):
    with pytest.raises(ValueError, match=message):
        SectionModel(**kwargs)
