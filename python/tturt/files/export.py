"""Writing arrays as files: one table per CSV (a header row of field names, arrays
flattened as name_0..name_n, numbers in their shortest exact form) and NumPy's npz."""
from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

#: Every CSV tturt writes ends its lines so (csv's own default is "\r\n"): one convention.
CSV_LINE_END = "\n"

#: The arrays of a SimulationResult, in the order its files list them.
TRAJECTORY_FIELDS = ("t", "eta", "nu", "alpha", "thrust", "configuration", "tilting", "dimless")


def flat_columns(arrays: dict) -> tuple[list[str], list[np.ndarray]]:
    """Column names and (N,) columns of named (N,) or (N, k) arrays: name, or name_0..name_{k-1}."""
    names, columns = [], []
    lengths = {len(np.asarray(v)) for v in arrays.values()}
    if len(lengths) > 1:
        raise ValueError(f"columns of different lengths: {sorted(lengths)}")
    for name, value in arrays.items():
        value = np.asarray(value)
        if value.ndim == 1:
            names.append(name)
            columns.append(value)
        else:
            value = value.reshape(len(value), -1)
            names += [f"{name}_{i}" for i in range(value.shape[1])]
            columns += [value[:, i] for i in range(value.shape[1])]
    return names, columns


def csv_writer(handle):
    """csv.writer with tturt's one line ending."""
    return csv.writer(handle, lineterminator=CSV_LINE_END)


def _plain(column: np.ndarray) -> list:
    if column.dtype == bool:
        return column.astype(int).tolist()  # 0/1, for any spreadsheet
    return column.tolist()  # Python numbers: csv writes floats in their shortest exact form


def write_csv(path, arrays: dict) -> Path:
    """One row per index of the (equally long) arrays; returns the path."""
    path = Path(path)
    names, columns = flat_columns(arrays)
    with open(path, "w", newline="") as f:
        writer = csv_writer(f)
        writer.writerow(names)
        writer.writerows(zip(*(_plain(c) for c in columns)))
    return path


def trajectory_arrays(result) -> dict:
    """A SimulationResult's rows by field name (TRAJECTORY_FIELDS): the npz keys and, flattened, the CSV columns."""
    return {name: np.asarray(getattr(result, name)) for name in TRAJECTORY_FIELDS}


def write_trajectory(folder, result, stem: str = "trajectory") -> list[Path]:
    """`stem`.npz (one array per field, exactly as recorded) and `stem`.csv in `folder`."""
    folder = Path(folder)
    arrays = trajectory_arrays(result)
    npz = folder / f"{stem}.npz"
    np.savez_compressed(npz, **arrays)
    return [npz, write_csv(folder / f"{stem}.csv", arrays)]


__all__ = ["CSV_LINE_END", "TRAJECTORY_FIELDS", "csv_writer", "flat_columns", "trajectory_arrays", "write_csv",
           "write_trajectory"]
