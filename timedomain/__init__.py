"""Time-domain simulator: Shinozuka-Deodatis wind histories, rheological self-excited forces, numba-compiled
integration. Imports only aero, wind and structure."""
