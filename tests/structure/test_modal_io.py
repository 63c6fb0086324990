"""Modal readers and writers: CSV and HDF5 round trips, the benchmark JSON reader's errors."""
import json

import numpy as np
import pytest

from buffet.reference import REFERENCE_DIR
from buffet.structure.modal_io import (
    CSV_NODES_FILE,
    read_iabse_modal,
    read_modal_csv,
    read_modal_hdf5,
    write_modal_csv,
    write_modal_hdf5,
)
from buffet.structure.multisection import multisection_model

STEP_2A = REFERENCE_DIR / "iabse-tg31" / "step-2a-full-bridge.json"


def _models():
    bridge = read_iabse_modal(STEP_2A)
    sections = multisection_model(1000.0, 7, {"z": 1e4, "theta": 1e6}, [("z", 1, 0.1), ("theta", 2, 0.3)],
                                  [0.01, 0.02], {"midspan": 500.0}, elevation=60.0, name="ms")
    return [bridge, sections]


def _assert_identical(a, b):
    for name in ("nodes", "frequency_Hz", "damping_ratio", "modal_mass", "shapes"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)
    assert dict(a.outputs) == dict(b.outputs)
    assert a.dofs == b.dofs


@pytest.mark.parametrize("model", _models(), ids=["iabse-2a", "multisection"])
def test_csv_round_trip(model, tmp_path):
    back = read_modal_csv(write_modal_csv(model, tmp_path / "model"))
    _assert_identical(model, back)


@pytest.mark.parametrize("model", _models(), ids=["iabse-2a", "multisection"])
def test_hdf5_round_trip(model, tmp_path):
    back = read_modal_hdf5(write_modal_hdf5(model, tmp_path / "model.h5"))
    _assert_identical(model, back)
    assert back.name == model.name


def test_hdf5_datasets_carry_units_and_dims(tmp_path):
    import h5py

    path = write_modal_hdf5(_models()[1], tmp_path / "m.h5")
    with h5py.File(path) as handle:
        assert handle["shapes"].attrs["units"].startswith("m or rad")
        assert list(handle["shapes"].attrs["dims"]) == ["node", "dof", "mode"]


def test_csv_errors_name_file_row_and_column(tmp_path):
    directory = write_modal_csv(_models()[1], tmp_path / "m")
    lines = (directory / CSV_NODES_FILE).read_text().splitlines()
    cells = lines[2].split(",")
    cells[5] = "nan"
    lines[2] = ",".join(cells)
    (directory / CSV_NODES_FILE).write_text("\n".join(lines) + "\n")
    header = lines[0].split(",")
    with pytest.raises(ValueError, match=rf"nodes.csv: row 3, column '{header[5]}' = 'nan': expected a finite"):
        read_modal_csv(directory)


def test_iabse_reader_names_the_file_and_key(tmp_path):
    data = json.loads(STEP_2A.read_text())
    data["structure"]["modal_stiffness"][4] *= 1.01
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(data))
    with pytest.raises(ValueError, match=r"bad.json: structure.modal_stiffness\[4\] = .*: expected modal_mass"):
        read_iabse_modal(path)
    data["structure"]["modal_stiffness"][4] /= 1.01
    del data["structure"]["mode_shapes"]
    path.write_text(json.dumps(data))
    with pytest.raises(ValueError, match="bad.json: structure.mode_shapes.values: required key missing"):
        read_iabse_modal(path)
