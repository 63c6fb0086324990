"""Turbulent wind shared by both solvers: mean profiles, turbulence intensity and length scales, one-sided spectra per
Hz, coherence, the cross-spectral matrix of a wind field, its factorisation, and the Shinozuka-Deodatis complex line
amplitudes that drive both solvers (thesis chapter 2)."""
