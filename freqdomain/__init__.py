"""Frequency-domain solver: static equilibrium, in-wind modes and flutter, multimode buffeting by the spectral method
and by the thesis's complex-amplitude method. Imports only aero, wind and structure."""
