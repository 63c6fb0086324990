"""Multi-sectional model of a simply supported deck with analytical sinusoidal mode shapes (thesis 5.3).

The thesis text stops before 5.3, so the model is defined here from first principles:

- A single span of length L [m] between supports at x = 0 and x = L is cut into N + 1 equal intervals of length
  ``dx = L / (N + 1)``. The N interior points ``x_i = i dx`` (i = 1..N) are the centres of N rigid sections of length
  dx, each carrying the DOFs of a sectional model; the two supports (i = 0 and N + 1) are nodes too, with zero
  displacement, so that a wind grid may reach the ends of the span.
- Each mode moves one DOF d with the shape ``phi(x) = sin(n pi x / L)`` (n half-waves, unit amplitude), the mode
  shape of a simply supported uniform beam or of a taut string.
- The generalised mass is the discrete sum over the sections, ``M = sum_i m_d dx sin^2(n pi x_i / L)``, with m_d the
  mass (or mass moment of inertia) per unit length of DOF d. For n < N + 1 the sum equals ``m_d L / 2``, the
  generalised mass of the continuous sine, exactly (the cosines ``cos(2 n pi i / (N + 1))`` sum to -1 over
  i = 1..N), so the discrete model and the continuous beam agree on M.
- With N = 4k - 1 sections the midspan (i = (N + 1) / 2) and the quarter point (i = (N + 1) / 4) are nodes.
"""
from typing import Mapping, Sequence

import numpy as np

from buffet.structure._checks import float_array, require_damping_ratio, require_positive, require_shape
from buffet.structure.dofs import DOFS, dof_index
from buffet.structure.modal import ModalModel


def section_centres(span: float, n_sections: int) -> np.ndarray:
    """Positions [m] of the N section centres ``x_i = i L / (N + 1)``, i = 1..N, on a span of length ``span`` [m]."""
    return np.arange(1, n_sections + 1) * span / (n_sections + 1)


def multisection_model(
    span: float,
    n_sections: int,
    mass: Mapping[str, float],
    modes: Sequence[tuple[str, int, float]],
    damping_ratio,
    outputs: Mapping[str, float],
    elevation: float = 0.0,
    name: str = "multisection",
) -> ModalModel:
    """A simply supported deck of N rigid sections with sinusoidal modes (module docstring).

    Parameters
    ----------
    span : float [m]
        Span length L, positive.
    n_sections : int
        Number N of rigid sections, at least 1.
    mass : mapping DOF name -> float [kg/m for y and z, kg m^2/m for theta]
        Mass per unit length of each DOF the model has, positive.
    modes : sequence of (dof, half_waves, frequency_Hz)
        One entry per mode: the DOF it moves, its number n of half-waves (1 <= n <= N) and its natural frequency
        [Hz].
    damping_ratio : float or (n_m,) array [-]
        Structural damping ratio, one for all modes or one per mode, in [0, 1).
    outputs : mapping str -> float [m]
        Output point name -> position x along the span; each must be a node (section centre or support).
    elevation : float [m]
        Height z of the deck (constant), used only for the node coordinates.
    name : str
        Label of the model.

    Returns
    -------
    ModalModel
        Nodes at the supports and the section centres (N + 2 nodes), x from 0 to L.
    """
    span = float(span)
    if not np.isfinite(span) or span <= 0.0:
        raise ValueError(f"span = {span}: expected a positive length [m]")
    if isinstance(n_sections, bool) or not isinstance(n_sections, (int, np.integer)) or n_sections < 1:
        raise ValueError(f"n_sections = {n_sections!r}: expected an integer >= 1")
    dofs = tuple(d for d in DOFS if d in mass)
    unknown = sorted(set(mass) - set(DOFS))
    if unknown:
        raise ValueError(f"mass: unknown DOF(s) {unknown}; expected names from {DOFS}")
    for dof in dofs:
        require_positive(f"mass[{dof!r}]", float_array(f"mass[{dof!r}]", [mass[dof]], 1))
    if not modes:
        raise ValueError("modes: expected at least one mode")
    dx = span / (n_sections + 1)
    x = np.concatenate(([0.0], section_centres(span, n_sections), [span]))
    frequency = np.empty(len(modes))
    modal_mass = np.empty(len(modes))
    shapes = np.zeros((x.size, len(DOFS), len(modes)))
    for j, (dof, half_waves, f) in enumerate(modes):
        if dof not in dofs:
            raise ValueError(f"modes[{j}]: DOF {dof!r} has no mass; expected one of {dofs}")
        if isinstance(half_waves, bool) or not isinstance(half_waves, (int, np.integer)) \
                or not 1 <= half_waves <= n_sections:
            raise ValueError(f"modes[{j}]: half_waves = {half_waves!r}: expected an integer in [1, {n_sections}]")
        phi = np.sin(half_waves * np.pi * x / span)
        phi[[0, -1]] = 0.0
        shapes[:, dof_index(dof), j] = phi
        modal_mass[j] = mass[dof] * dx * np.sum(phi[1:-1] ** 2)
        frequency[j] = f
    if np.ndim(damping_ratio) == 0:
        damping_ratio = np.full(len(modes), damping_ratio, dtype=float)
    damping = float_array("damping_ratio", damping_ratio, 1)
    require_shape("damping_ratio", damping, (len(modes),))
    require_damping_ratio("damping_ratio", damping)
    output_nodes = {}
    for point, position in outputs.items():
        index = int(round(float(position) / dx))
        if not 0 <= index < x.size or abs(x[index] - position) > 1e-9 * span:
            raise ValueError(
                f"outputs[{point!r}] = {position} m: expected a node position, i.e. a multiple of L / (N + 1) = "
                f"{dx} m in [0, {span}] m"
            )
        output_nodes[point] = index
    nodes = np.column_stack([x, np.zeros_like(x), np.full_like(x, float(elevation))])
    return ModalModel(
        name=name,
        nodes=nodes,
        frequency_Hz=frequency,
        damping_ratio=damping,
        modal_mass=modal_mass,
        shapes=shapes,
        outputs=output_nodes,
        dofs=dofs,
    )
