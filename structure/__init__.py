"""Structural models shared by both solvers: sectional (2/3-DOF), modal full-bridge and multi-sectional models, and the
structural-to-wind grid mapping (thesis chapter 3 and appendix C)."""
from buffet.structure.dofs import DOFS, dof_index
from buffet.structure.grids import WindGrid, wind_grid
from buffet.structure.modal import ModalModel
from buffet.structure.multisection import multisection_model
from buffet.structure.section import SectionModel

__all__ = ["DOFS", "dof_index", "ModalModel", "SectionModel", "WindGrid", "wind_grid", "multisection_model"]
