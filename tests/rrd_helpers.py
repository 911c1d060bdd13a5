"""Reading a rerun recording back with rerun's own reader (the viewer extra), for the tests."""
from __future__ import annotations

import numpy as np


def read_rrd(path) -> dict:
    """The recording read back with rerun's own reader: {entity path: {column: numpy array}},
    a chunk's rows concatenated in time order (static entities: their one row)."""
    from rerun.chunk import RrdReader

    entities: dict = {}
    for chunk in RrdReader(str(path)).stream():
        batch = chunk.to_record_batch()
        columns = entities.setdefault(chunk.entity_path, {})
        for name in batch.schema.names:
            if name.startswith("rerun.controls"):
                continue
            column = batch.column(name)
            if str(column.type).startswith("timestamp"):  # log_time: ns since the epoch, as integers
                column = column.cast("int64")
            values = column.to_pylist()
            columns.setdefault(name, []).extend(values)
    for columns in entities.values():
        if "time" in columns:
            order = np.argsort([t.total_seconds() if hasattr(t, "total_seconds") else t for t in columns["time"]],
                               kind="stable")
            for name in columns:
                columns[name] = [columns[name][i] for i in order]
    return entities


def seconds(times) -> np.ndarray:
    """A duration timeline's values in s (rerun reads them back as timedeltas)."""
    return np.array([t.total_seconds() if hasattr(t, "total_seconds") else t * 1e-9 for t in times])
