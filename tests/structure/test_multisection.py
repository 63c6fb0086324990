"""Multi-sectional model: sinusoidal shapes on a simply supported span, generalised masses by the discrete sum."""
import numpy as np
import pytest

from buffet.structure.multisection import multisection_model, section_centres

MASS = {"z": 22740.0, "theta": 2.47e6}


def test_discrete_generalised_mass_equals_the_continuous_sine():
    """sum_i m dx sin^2(n pi i / (N + 1)) = m L / 2 for 1 <= n <= N (closed form of the cosine sum)."""
    for n_sections in (3, 7, 51):
        modes = [("z", n, 0.1 * n) for n in range(1, n_sections + 1)]
        model = multisection_model(1000.0, n_sections, MASS, modes, 0.01, {"end": 1000.0})
        np.testing.assert_allclose(model.modal_mass, MASS["z"] * 1000.0 / 2, rtol=1e-12)


def test_shapes_are_sines_that_vanish_at_the_supports():
    model = multisection_model(1624.0, 51, MASS, [("z", 2, 0.1), ("theta", 1, 0.28)], [0.003, 0.004],
                               {"midspan": 812.0, "quarter": 406.0})
    x = model.nodes[:, 0]
    np.testing.assert_allclose(x[1:-1], section_centres(1624.0, 51))
    assert x[0] == 0.0 and x[-1] == 1624.0
    np.testing.assert_allclose(model.shapes[:, 1, 0], np.sin(2 * np.pi * x / 1624.0), atol=1e-15)
    np.testing.assert_allclose(model.shapes[:, 2, 1], np.sin(np.pi * x / 1624.0), atol=1e-15)
    assert np.all(model.shapes[:, 0, :] == 0.0) and np.all(model.shapes[:, 2, 0] == 0.0)
    assert model.dofs == ("z", "theta")
    assert model.nodes[model.outputs["midspan"], 0] == 812.0
    assert model.nodes[model.outputs["quarter"], 0] == 406.0
    np.testing.assert_array_equal(model.damping_ratio, [0.003, 0.004])


@pytest.mark.parametrize("kwargs, message", [
    (dict(outputs={"midspan": 800.0}), "expected a node position"),
    (dict(modes=[("z", 52, 0.1)]), r"half_waves = 52: expected an integer in \[1, 51\]"),
    (dict(modes=[("y", 1, 0.1)]), "has no mass"),
    (dict(mass={"z": -1.0}), "positive"),
    (dict(damping_ratio=[0.1, 0.2]), "shape"),
    (dict(span=-5.0), "positive length"),
])
def test_bad_multisection_input_is_refused(kwargs, message):
    arguments = dict(span=1624.0, n_sections=51, mass=MASS, modes=[("z", 1, 0.1)], damping_ratio=0.003,
                     outputs={"midspan": 812.0})
    arguments.update(kwargs)
    with pytest.raises(ValueError, match=message):
        multisection_model(**arguments)
