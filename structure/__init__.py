"""Structural models shared by both solvers: sectional (2/3-DOF), modal full-bridge and multi-sectional models, and the
structural-to-wind grid mapping (thesis chapter 3 and appendix C)."""
