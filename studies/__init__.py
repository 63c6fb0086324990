"""Parametric studies of issue 6 (thesis 5.2.2, 5.3.2, 6.2-6.4), each run by both solvers so that a study is also a
verification: ``buffet study NAME CASE`` (compare/cli/study.py). The shared machinery is :mod:`compare.studies.base`;
one module per study."""

#: Command name -> (module, title) of each study; the modules are imported only when a study runs.
STUDIES = {
    "grid-resolution": ("buffet.studies.grid_resolution", "wind grid resolution (thesis 6.2), default iabse-2a"),
    "uw-coherence": ("buffet.studies.uw_coherence",
                     "coherence between the u and w components (thesis 6.3), default iabse-2a"),
    "spanwise-mean": ("buffet.studies.spanwise_mean",
                      "span-wise variation of the mean wind (thesis 6.4), default iabse-2a"),
    "rigid-deformable": ("buffet.studies.rigid_deformable",
                         "rigid against deformable multi-sectional model (thesis 5.3.2), default multisection"),
    "harmonic-gust": ("buffet.studies.harmonic_gust",
                      "mono- and bi-harmonic vertical gusts, FD transfer against TD steady state (thesis 5.2.2), "
                      "default iabse-1.1a"),
}
