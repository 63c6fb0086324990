"""The modal model of the IABSE TG3.1 step-2a bridge, read from the benchmark JSON."""
import json

import numpy as np
import pytest

from buffet.reference import REFERENCE_DIR
from buffet.structure.grids import wind_grid
from buffet.structure.modal import ModalModel
from buffet.structure.modal_io import read_iabse_modal

STEP_2A = REFERENCE_DIR / "iabse-tg31" / "step-2a-full-bridge.json"
# Section masses of the Great Belt deck in IABSE steps 1.1 (step-1.1c JSON): m [kg/m], I [kg m^2/m].
DECK_MASS, DECK_INERTIA = 22740.0, 2.47e6


@pytest.fixture(scope="module")
def bridge():
    return read_iabse_modal(STEP_2A)


@pytest.fixture(scope="module")
def data():
    return json.loads(STEP_2A.read_text())["structure"]


def test_stiffness_over_mass_is_omega_squared(bridge, data):
    """The benchmark lists modal stiffnesses as well: K / M = (2 pi f)^2 for every mode, as listed."""
    np.testing.assert_allclose(bridge.modal_stiffness, data["modal_stiffness"], rtol=1e-12)
    np.testing.assert_allclose(np.array(data["modal_stiffness"]) / bridge.modal_mass,
                               (2 * np.pi * np.array(data["frequency_Hz"])) ** 2, rtol=1e-12)


def test_generalised_masses_follow_from_the_shapes_and_the_deck_mass(bridge):
    """The shapes are scaled to the listed modal masses: integrating m phi_y^2 + m phi_z^2 (translation modes) or
    I phi_theta^2 (torsion modes 9 and 11) over the deck with the step-1.1 section masses gives them back.
    Tolerance 1 %: the shapes are tabulated to three decimals and the trapezoidal rule on 24-52 m spacing is
    second order (the largest difference found is 0.33 %, mode 5)."""
    grid = wind_grid(bridge)
    translation = DECK_MASS * grid.integrate(grid.shapes[:, 0, :] ** 2 + grid.shapes[:, 1, :] ** 2)
    torsion = DECK_INERTIA * grid.integrate(grid.shapes[:, 2, :] ** 2)
    torsion_modes = [8, 10]
    others = [j for j in range(12) if j not in torsion_modes]
    np.testing.assert_allclose(translation[others], bridge.modal_mass[others], rtol=0.01)
    np.testing.assert_allclose(torsion[torsion_modes], bridge.modal_mass[torsion_modes], rtol=0.01)


def test_output_points_are_the_benchmark_nodes(bridge):
    """Midspan is node 36 at x = 0 and the quarter point node 26 at x = -400 m (1-based ids in the file)."""
    assert dict(bridge.outputs) == {"midspan": 35, "quarter": 25}
    assert bridge.nodes[35, 0] == 0.0 and bridge.nodes[25, 0] == -400.0
    assert bridge.output_keys == ("midspan.y", "midspan.z", "midspan.theta", "quarter.y", "quarter.z",
                                  "quarter.theta")
    assert bridge.shapes.shape == (71, 3, 12)
    np.testing.assert_array_equal(bridge.output_matrix(["quarter.z"])[0], bridge.shapes[25, 1, :])


def _model(**changes):
    fields = dict(name="m", nodes=[[0, 0, 0], [1, 0, 0]], frequency_Hz=[1.0], damping_ratio=[0.01],
                  modal_mass=[1.0], shapes=np.zeros((2, 3, 1)), outputs={"a": 1}, dofs=("y", "z", "theta"))
    fields.update(changes)
    return ModalModel(**fields)


@pytest.mark.parametrize("changes, message", [
    (dict(nodes=[[1, 0, 0], [0, 0, 0]]), "strictly increasing"),
    (dict(modal_mass=[-1.0]), r"modal_mass\[0\] = -1.0: expected a positive number"),
    (dict(damping_ratio=[1.0]), r"damping_ratio\[0\] = 1.0: expected a damping ratio in \[0, 1\)"),
    (dict(frequency_Hz=[np.inf]), "finite"),
    (dict(shapes=np.zeros((2, 2, 1))), "shape"),
    (dict(outputs={"a": 2}), "node index"),
    (dict(outputs={"a.b": 0}), "without '.'"),
    (dict(dofs=("z",), shapes=np.ones((2, 3, 1))), "no DOF 'y'"),
])
def test_bad_models_are_refused(changes, message):
    with pytest.raises(ValueError, match=message):
        _model(**changes)


def test_model_arrays_are_read_only():
    model = _model()
    with pytest.raises(ValueError):
        model.shapes[0, 0, 0] = 1.0
