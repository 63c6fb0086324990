"""Sectional models: a rigid deck section on springs, 2-DOF (z, theta) or 3-DOF (y, z, theta), with uncoupled
structural mass, stiffness and damping per unit length (thesis 1.2, the IABSE TG3.1 steps 1.1)."""
from dataclasses import dataclass, field

import numpy as np

from buffet.structure._checks import float_array, require_damping_ratio, require_positive, require_shape
from buffet.structure.dofs import DOFS, dof_index
from buffet.structure.modal import ModalModel

SECTION_POINT = "section"


@dataclass(frozen=True)
class SectionModel:
    """A rigid section with one uncoupled spring per DOF.

    Parameters
    ----------
    dofs : tuple of str
        DOFs of the section in :data:`structure.dofs.DOFS` order, e.g. ``("z", "theta")``.
    mass : (n_d,) array [kg/m for y and z, kg m^2/m for theta]
        Mass per unit length for each DOF.
    frequency_Hz : (n_d,) array [Hz], optional
        Natural frequency of each DOF. Give this or ``stiffness``, not both; the other is derived
        (``k = m (2 pi f)^2``).
    damping_ratio : (n_d,) array [-]
        Structural damping ratio of each DOF, in [0, 1).
    stiffness : (n_d,) array [N/m/m for y and z, N m/rad/m for theta], optional, keyword only
        Spring stiffness per unit length for each DOF.
    """

    dofs: tuple[str, ...]
    mass: np.ndarray
    frequency_Hz: np.ndarray | None = None
    damping_ratio: np.ndarray | None = None
    stiffness: np.ndarray | None = field(default=None, kw_only=True)

    def __post_init__(self):
        set_ = object.__setattr__
        dofs = tuple(self.dofs)
        if not dofs or any(d not in DOFS for d in dofs) or list(dofs) != sorted(set(dofs), key=DOFS.index):
            raise ValueError(f"dofs: expected distinct names from {DOFS} in that order, got {dofs}")
        n = len(dofs)
        mass = float_array("mass", self.mass, 1)
        require_shape("mass", mass, (n,))
        require_positive("mass", mass)
        if (self.frequency_Hz is None) == (self.stiffness is None):
            raise ValueError("give exactly one of frequency_Hz [Hz] or stiffness [N/m/m, N m/rad/m]")
        if self.frequency_Hz is not None:
            frequency = float_array("frequency_Hz", self.frequency_Hz, 1)
            require_shape("frequency_Hz", frequency, (n,))
            require_positive("frequency_Hz", frequency)
            stiffness = mass * (2.0 * np.pi * frequency) ** 2
        else:
            stiffness = float_array("stiffness", self.stiffness, 1)
            require_shape("stiffness", stiffness, (n,))
            require_positive("stiffness", stiffness)
            frequency = np.sqrt(stiffness / mass) / (2.0 * np.pi)
        if self.damping_ratio is None:
            raise ValueError("damping_ratio: required, one value per DOF in [0, 1)")
        damping = float_array("damping_ratio", self.damping_ratio, 1)
        require_shape("damping_ratio", damping, (n,))
        require_damping_ratio("damping_ratio", damping)
        for array in (frequency, stiffness):
            array.setflags(write=False)
        set_(self, "dofs", dofs)
        set_(self, "mass", mass)
        set_(self, "frequency_Hz", frequency)
        set_(self, "stiffness", stiffness)
        set_(self, "damping_ratio", damping)

    def as_modal(self, name: str = SECTION_POINT) -> ModalModel:
        """The section as a one-node modal model: one mode per DOF with a unit shape on that DOF, generalised mass
        equal to the mass per unit length (the wind grid of a section is one node of weight 1 m), output point
        ``"section"``."""
        n = len(self.dofs)
        shapes = np.zeros((1, len(DOFS), n))
        for mode, dof in enumerate(self.dofs):
            shapes[0, dof_index(dof), mode] = 1.0
        return ModalModel(
            name=name,
            nodes=np.zeros((1, 3)),
            frequency_Hz=self.frequency_Hz,
            damping_ratio=self.damping_ratio,
            modal_mass=self.mass,
            shapes=shapes,
            outputs={SECTION_POINT: 0},
            dofs=self.dofs,
        )
