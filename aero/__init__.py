"""Deck aerodynamics shared by both solvers: flutter derivatives (PoliMi notation inside the code, Scanlan's at the
edges), Theodorsen and Sears functions, admittance, static coefficients, quasi-steady theory, and the assembly of the
section matrices K_aero, R_aero and A_m (thesis chapter 1)."""
