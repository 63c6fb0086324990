"""Readers and writers of modal models: the IABSE TG3.1 benchmark JSON, and a documented CSV and HDF5 layout.

File layouts are the constants below (documented for users in reference/cases/README.md). In every file node
numbers are 1-based, as in the benchmark; inside the code node indices are 0-based.

CSV: a directory holding three files.

- ``modes.csv``: header :data:`CSV_MODE_COLUMNS`, one row per mode in order.
- ``nodes.csv``: header ``node, x_m, y_m, z_m`` then, for each mode j = 1..n_m and each DOF the model has (in
  DOFS order), a column ``<dof>_<j>`` (e.g. ``z_1, theta_1, z_2, ...``) [m or rad per unit modal coordinate].
  The DOF columns present define the model's DOFs.
- ``outputs.csv``: header :data:`CSV_OUTPUT_COLUMNS`, one row per output point.

HDF5: one file with the datasets of :data:`HDF5_DATASETS` (each with ``units`` and ``dims`` attributes), a group
``outputs`` whose attributes map point name -> node number, and file attributes ``name`` and ``dofs``.
"""
import csv
import json
from pathlib import Path

import numpy as np

from buffet.structure._checks import (
    float_array,
    require_damping_ratio,
    require_increasing,
    require_positive,
    require_shape,
)
from buffet.structure._lazy import lazy_module
from buffet.structure.dofs import DOFS, dof_index
from buffet.structure.modal import ModalModel

h5py = lazy_module("h5py")

CSV_MODES_FILE = "modes.csv"
CSV_NODES_FILE = "nodes.csv"
CSV_OUTPUTS_FILE = "outputs.csv"
CSV_MODE_COLUMNS = ("mode", "frequency_Hz", "damping_ratio", "modal_mass")
CSV_NODE_COLUMNS = ("node", "x_m", "y_m", "z_m")
CSV_OUTPUT_COLUMNS = ("point", "node")

# dataset name -> (dims, units)
HDF5_DATASETS = {
    "nodes": (("node", "coordinate"), "m"),
    "frequency_Hz": (("mode",), "Hz"),
    "damping_ratio": (("mode",), "1"),
    "modal_mass": (("mode",), "kg per unit modal coordinate (kg m^2 for rotation modes)"),
    "shapes": (("node", "dof", "mode"), "m or rad per unit modal coordinate (dof order y, z, theta)"),
}
HDF5_OUTPUTS_GROUP = "outputs"

# Benchmark JSON: component order of structure.mode_shapes.values[node][component][mode], and the modal stiffness
# consistency tolerance (the file lists both M and K; they must agree with the frequencies).
IABSE_SHAPE_COMPONENTS = ("y", "z", "rx")
IABSE_STIFFNESS_RTOL = 1e-9


def _json_path_error(path: Path, error: ValueError) -> ValueError:
    return ValueError(f"{path}: {error}")


def read_iabse_modal(path, name: str | None = None) -> ModalModel:
    """Modal model of the IABSE TG3.1 step-2a JSON (reference/iabse-tg31/step-2a-full-bridge.json).

    Reads ``structure.nodes.rows`` (id, x, y, z [m], ids 1..n in order), ``structure.frequency_Hz``,
    ``structure.damping_ratio`` (one value for every mode, or one per mode), ``structure.modal_mass``,
    ``structure.modal_stiffness`` (checked against ``M (2 pi f)^2``), ``structure.mode_shapes.values``
    ``[node][component][mode]`` with components (y, z, rx) = (y, z, theta), scaled to the listed modal masses, and
    ``structure.outputs.<point>.node`` (1-based; ``x_m`` checked against the node). Errors name the file and key.
    """
    path = Path(path)
    data = json.loads(path.read_text())
    try:
        return _iabse_modal(data, name or data.get("name", path.stem))
    except ValueError as error:
        raise _json_path_error(path, error) from None


def _iabse_modal(data, name: str) -> ModalModel:
    def get(keys: str):
        value = data
        for key in keys.split("."):
            if not isinstance(value, dict) or key not in value:
                raise ValueError(f"{keys}: required key missing")
            value = value[key]
        return value

    rows = float_array("structure.nodes.rows", get("structure.nodes.rows"), 2)
    if rows.shape[1] != 4 or rows.shape[0] < 2:
        raise ValueError(f"structure.nodes.rows: expected shape (n_nodes >= 2, 4) for (id, x, y, z), got {rows.shape}")
    n_nodes = rows.shape[0]
    if np.any(rows[:, 0] != np.arange(1, n_nodes + 1)):
        raise ValueError("structure.nodes.rows[:, 0]: expected node ids 1..n in order")
    require_increasing("structure.nodes.rows[:, 1] (x)", rows[:, 1])
    frequency = float_array("structure.frequency_Hz", get("structure.frequency_Hz"), 1)
    require_positive("structure.frequency_Hz", frequency)
    n_modes = frequency.size
    mass = float_array("structure.modal_mass", get("structure.modal_mass"), 1)
    require_shape("structure.modal_mass", mass, (n_modes,))
    require_positive("structure.modal_mass", mass)
    raw_damping = get("structure.damping_ratio")
    damping = float_array("structure.damping_ratio", np.full(n_modes, raw_damping) if np.ndim(raw_damping) == 0
                          else raw_damping, 1)
    require_shape("structure.damping_ratio", damping, (n_modes,))
    require_damping_ratio("structure.damping_ratio", damping)
    stiffness = float_array("structure.modal_stiffness", get("structure.modal_stiffness"), 1)
    require_shape("structure.modal_stiffness", stiffness, (n_modes,))
    expected = mass * (2.0 * np.pi * frequency) ** 2
    off = np.flatnonzero(np.abs(stiffness - expected) > IABSE_STIFFNESS_RTOL * expected)
    if off.size:
        j = int(off[0])
        raise ValueError(f"structure.modal_stiffness[{j}] = {stiffness[j]}: expected modal_mass (2 pi frequency)^2 = "
                         f"{expected[j]}")
    shapes = float_array("structure.mode_shapes.values", get("structure.mode_shapes.values"), 3)
    require_shape("structure.mode_shapes.values", shapes, (n_nodes, len(IABSE_SHAPE_COMPONENTS), n_modes))
    outputs = {}
    for point, spec in get("structure.outputs").items():
        key = f"structure.outputs.{point}"
        node = spec.get("node") if isinstance(spec, dict) else None
        if isinstance(node, bool) or not isinstance(node, int) or not 1 <= node <= n_nodes:
            raise ValueError(f"{key}.node = {node!r}: expected a node id in [1, {n_nodes}]")
        if "x_m" in spec and spec["x_m"] != rows[node - 1, 1]:
            raise ValueError(f"{key}.x_m = {spec['x_m']}: expected the x of node {node}, {rows[node - 1, 1]}")
        outputs[point] = node - 1
    return ModalModel(name=name, nodes=rows[:, 1:], frequency_Hz=frequency, damping_ratio=damping,
                      modal_mass=mass, shapes=shapes, outputs=outputs, dofs=DOFS)


def write_modal_csv(model: ModalModel, directory) -> Path:
    """Write ``model`` in the CSV layout (module docstring) into ``directory`` (created if needed)."""
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    with open(directory / CSV_MODES_FILE, "w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(CSV_MODE_COLUMNS)
        for j in range(model.n_modes):
            writer.writerow([j + 1, repr(float(model.frequency_Hz[j])), repr(float(model.damping_ratio[j])),
                             repr(float(model.modal_mass[j]))])
    shape_columns = [(dof, j) for j in range(model.n_modes) for dof in model.dofs]
    with open(directory / CSV_NODES_FILE, "w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(list(CSV_NODE_COLUMNS) + [f"{dof}_{j + 1}" for dof, j in shape_columns])
        for i, node in enumerate(model.nodes):
            shapes = [repr(float(model.shapes[i, dof_index(dof), j])) for dof, j in shape_columns]
            writer.writerow([i + 1] + [repr(float(c)) for c in node] + shapes)
    with open(directory / CSV_OUTPUTS_FILE, "w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(CSV_OUTPUT_COLUMNS)
        for point, node in model.outputs.items():
            writer.writerow([point, node + 1])
    return directory


def _read_csv(path: Path, required: tuple[str, ...]) -> tuple[list[str], list[list[str]]]:
    with open(path, newline="") as handle:
        rows = list(csv.reader(handle))
    if not rows or tuple(rows[0][: len(required)]) != required:
        found = rows[0] if rows else []
        raise ValueError(f"{path}: header: expected columns starting {list(required)}, got {found}")
    return rows[0], rows[1:]


def _numbers(path: Path, header: list[str], rows: list[list[str]]) -> np.ndarray:
    table = np.empty((len(rows), len(header)))
    for r, row in enumerate(rows):
        if len(row) != len(header):
            raise ValueError(f"{path}: row {r + 2}: expected {len(header)} columns, got {len(row)}")
        for c, value in enumerate(row):
            try:
                table[r, c] = float(value)
            except ValueError:
                table[r, c] = np.nan
            if not np.isfinite(table[r, c]):
                raise ValueError(f"{path}: row {r + 2}, column {header[c]!r} = {value!r}: expected a finite number")
    return table


def read_modal_csv(directory, name: str | None = None) -> ModalModel:
    """Read a modal model written in the CSV layout (module docstring). Errors name the file, row and column."""
    directory = Path(directory)
    header, rows = _read_csv(directory / CSV_MODES_FILE, CSV_MODE_COLUMNS)
    modes = _numbers(directory / CSV_MODES_FILE, header, rows)
    n_modes = modes.shape[0]
    if np.any(modes[:, 0] != np.arange(1, n_modes + 1)):
        raise ValueError(f"{directory / CSV_MODES_FILE}: column 'mode': expected 1..n in order")
    header, rows = _read_csv(directory / CSV_NODES_FILE, CSV_NODE_COLUMNS)
    table = _numbers(directory / CSV_NODES_FILE, header, rows)
    n_nodes = table.shape[0]
    if np.any(table[:, 0] != np.arange(1, n_nodes + 1)):
        raise ValueError(f"{directory / CSV_NODES_FILE}: column 'node': expected 1..n in order")
    shape_header = header[len(CSV_NODE_COLUMNS):]
    dofs = tuple(d for d in DOFS if f"{d}_1" in shape_header)
    expected = [f"{dof}_{j + 1}" for j in range(n_modes) for dof in dofs]
    if shape_header != expected:
        raise ValueError(f"{directory / CSV_NODES_FILE}: header: expected shape columns {expected}, got "
                         f"{shape_header}")
    shapes = np.zeros((n_nodes, len(DOFS), n_modes))
    for column, label in enumerate(shape_header):
        dof, _, mode = label.rpartition("_")
        shapes[:, dof_index(dof), int(mode) - 1] = table[:, len(CSV_NODE_COLUMNS) + column]
    header, rows = _read_csv(directory / CSV_OUTPUTS_FILE, CSV_OUTPUT_COLUMNS)
    outputs = {}
    for r, row in enumerate(rows):
        try:
            outputs[row[0]] = int(row[1]) - 1
        except (IndexError, ValueError):
            raise ValueError(f"{directory / CSV_OUTPUTS_FILE}: row {r + 2}: expected 'point, node number', got "
                             f"{row}") from None
    try:
        return ModalModel(name=name or directory.name, nodes=table[:, 1:4], frequency_Hz=modes[:, 1],
                          damping_ratio=modes[:, 2], modal_mass=modes[:, 3], shapes=shapes, outputs=outputs,
                          dofs=dofs)
    except ValueError as error:
        raise ValueError(f"{directory}: {error}") from None


def write_modal_hdf5(model: ModalModel, path) -> Path:
    """Write ``model`` in the HDF5 layout (module docstring)."""
    path = Path(path)
    with h5py.File(path, "w") as handle:
        handle.attrs["name"] = model.name
        handle.attrs["dofs"] = list(model.dofs)
        for dataset, (dims, units) in HDF5_DATASETS.items():
            data = handle.create_dataset(dataset, data=getattr(model, dataset))
            data.attrs["dims"] = list(dims)
            data.attrs["units"] = units
        group = handle.create_group(HDF5_OUTPUTS_GROUP)
        for point, node in model.outputs.items():
            group.attrs[point] = node + 1
    return path


def read_modal_hdf5(path, name: str | None = None) -> ModalModel:
    """Read a modal model written in the HDF5 layout (module docstring). Errors name the file and dataset."""
    path = Path(path)
    with h5py.File(path, "r") as handle:
        missing = [d for d in HDF5_DATASETS if d not in handle] + \
            ([HDF5_OUTPUTS_GROUP] if HDF5_OUTPUTS_GROUP not in handle else [])
        if missing:
            raise ValueError(f"{path}: missing dataset(s) {missing}; expected {list(HDF5_DATASETS)} and group "
                             f"{HDF5_OUTPUTS_GROUP!r}")
        arrays = {d: handle[d][()] for d in HDF5_DATASETS}
        outputs = {point: int(node) - 1 for point, node in handle[HDF5_OUTPUTS_GROUP].attrs.items()}
        stored_name = handle.attrs.get("name", path.stem)
        dofs = tuple(str(d) for d in handle.attrs.get("dofs", DOFS))
    try:
        return ModalModel(name=name or str(stored_name), outputs=outputs, dofs=dofs, **arrays)
    except ValueError as error:
        raise ValueError(f"{path}: {error}") from None
