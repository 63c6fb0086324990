"""Runs wawi 0.0.19 on IABSE step 2a as its users run it; called by benchmarks/fd_full_bridge.py with the python of
the wawi environment (wawi is not a project dependency).

Usage: ``python _wawi_driver.py STEP_2A_JSON U N_FREQUENCIES`` -> prints JSON ``{"rms": {key: value}, "solve_s"}``.

The model is built from the benchmark file alone, in wawi's own input format (``wawi.io.import_folder``): beam
elements through the 71 deck nodes, the modal file (mode shapes on uy, uz, rx), the static coefficients with the
moment in wawi's sign (rx nose-down for wind along +y), the 18 flutter derivatives converted from the PoliMi tables
to Scanlan's notation at wawi's reduced velocity ``v = U / (B omega) = V* / (2 pi)``, Davenport's admittance on
every force and component, von Karman spectra and Davenport's coherence. ``Model.run_freqsim`` then runs with its
defaults: its aerodynamic matrices and wind action are evaluated on wawi's own reduced set of frequencies and
interpolated to the asked ones (with a full evaluation the RMS moves by 0.1 %), on ``N_FREQUENCIES`` circular
frequencies ``np.linspace(1e-4, 4, N)`` [rad/s]. Only ``run_freqsim`` is timed; the RMS is wawi's
``get_result_std`` at the midspan and quarter-point nodes of the file.
"""
import json
import sys
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np

if not hasattr(np, "trapz"):
    np.trapz = np.trapezoid  # wawi 0.0.19 calls np.trapz, which numpy 2.4 removed

from wawi.io import import_folder  # noqa: E402
from wawi.model import Windstate  # noqa: E402
from wawi.wind import ADs  # noqa: E402

#: wawi's settings of the run (the benchmark's values; Au, Aw are wawi's von Karman constants).
STRUCTURAL_DAMPING = 0.003
WIND = dict(Iu=0.1, Iw=0.05, Au=6.8, Aw=9.4, Cuy=10.0, Cwy=6.5, Cuz=10.0, Cwz=3.0, Lux=200.0, Lwx=20.0,
            rho=1.22, spectrum_type="vonKarman")


def _table(entry):
    """A PoliMi derivative as a function of wawi's reduced velocity v = V* / (2 pi), linear with held ends."""
    v = np.array(entry["reduced_velocity"]) / (2 * np.pi)
    value = np.array(entry["value"])
    return lambda x: np.interp(x, v, value)


def _scanlan(polimi):
    """Scanlan's 18 derivatives (wawi's names and signs) from the PoliMi tables (thesis eqs. 1.36-1.40)."""
    def row(letter):
        d = [polimi[f"{letter}{i}"] for i in range(1, 7)]
        if letter == "p":
            return [lambda v: -d[4](v) * v, lambda v: -d[1](v) * v, lambda v: d[2](v) * v**2,
                    lambda v: d[5](v) * np.pi / 2, lambda v: -d[0](v) * v, lambda v: d[3](v) * np.pi / 2]
        return [lambda v: -d[0](v) * v, lambda v: -d[1](v) * v, lambda v: d[2](v) * v**2,
                lambda v: d[3](v) * np.pi / 2, lambda v: -d[4](v) * v, lambda v: d[5](v) * np.pi / 2]

    H, A, P = row("h"), row("a"), row("p")
    minus = lambda g: (lambda v: -g(v))  # noqa: E731
    return dict(A1=minus(A[0]), A2=A[1], A3=A[2], A4=minus(A[3]), A5=minus(A[4]), A6=minus(A[5]),
                H1=H[0], H2=minus(H[1]), H3=minus(H[2]), H4=H[3], H5=H[4], H6=H[5],
                P1=P[0], P2=minus(P[1]), P3=minus(P[2]), P4=P[3], P5=P[4], P6=P[5])


def _davenport(reduced_frequency):
    x = 7.0 * reduced_frequency
    return 2.0 * (x - 1.0 + np.exp(-x)) / x**2


def build(case, folder):
    structure = case["structure"]
    nodes = np.array(structure["nodes"]["rows"])
    n_nodes = len(nodes)
    shapes = np.array(structure["mode_shapes"]["values"])  # (node, (y, z, rx), mode)
    phi = np.zeros((n_nodes, 6, shapes.shape[2]))
    phi[:, 1:4, :] = shapes
    elements = list(range(1, n_nodes))
    files = {
        "element.json": {"element_matrix": [[i + 1, i + 1, i + 2] for i in range(n_nodes - 1)],
                         "node_matrix": nodes.tolist()},
        "modal.json": {"local": False, "phi": {"full": phi.reshape(n_nodes * 6, -1).tolist()},
                       "m": structure["modal_mass"], "k": structure["modal_stiffness"], "phi_x": {}},
        "orientations.json": {"girder": {"e3": [0, 0, 1], "elements": elements}},
    }
    static = case["aerodynamics"]["static_coefficients"]
    files["aero_sections.json"] = {"girder": {
        "B": case["deck"]["B_m"], "D": case["deck"]["D_m"], "Cd": static["CD"], "dCd": static["dCD_dalpha"],
        "Cl": static["CL"], "dCl": static["dCL_dalpha"], "Cm": -static["CM"], "dCm": -static["dCM_dalpha"],
        "elements": elements}}
    for name, content in files.items():
        (folder / name).write_text(json.dumps(content))
    model = import_folder(str(folder))
    model.modal_dry.xi0 = STRUCTURAL_DAMPING
    polimi = {k: _table(v) for k, v in case["aerodynamics"]["flutter_derivatives"].items() if k != "note"}
    for section in model.aero.sections.values():
        section.ADs = ADs(**_scanlan(polimi))
        section.admittance = lambda f_star: np.full((4, 3), _davenport(f_star))
    return model


def main():
    path, U, n_frequencies = Path(sys.argv[1]), float(sys.argv[2]), int(sys.argv[3])
    case = json.loads(path.read_text())
    warnings.filterwarnings("ignore")
    with tempfile.TemporaryDirectory() as folder:
        model = build(case, Path(folder))
    model.aero.windstate = Windstate(U, 90, x_ref=[0, 0, 0], **WIND)
    start = time.perf_counter()
    model.run_freqsim(np.linspace(1e-4, 4.0, n_frequencies), include_selfexcited=["aero"],
                      include_action=["aero"], print_progress=False)
    solve = time.perf_counter() - start
    std = model.get_result_std(key="full")
    rms = {}
    for point, output in case["structure"]["outputs"].items():
        dofs = model.eldef.node_dof_lookup(output["node"])[1:4]
        for dof, index in zip(("y", "z", "theta"), dofs):
            rms[f"{point}.{dof}"] = float(std[index])
    print(json.dumps({"rms": rms, "solve_s": solve}))


if __name__ == "__main__":
    main()
