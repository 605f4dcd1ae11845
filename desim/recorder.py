"""Columnar buffers of a run -> Parquet tables, and the flat summary.json.

A table is declared with its schema, so an empty table is still written with typed columns.
Rows are appended one at a time or as whole columns (arrays, one call per event).
"""

import json
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

_SCALAR_TYPES = frozenset((str, bytes, int, float, bool, type(None), np.float64, np.int64, np.bool_))
"""Types that are always a value repeated down the rows (checked by identity: the common case)."""


def _is_column(value) -> bool:
    """A column (array, list, tuple), not a scalar repeated down the rows (np.ndim with fast paths)."""
    kind = type(value)
    if kind in _SCALAR_TYPES:
        return False
    if kind is np.ndarray:
        return value.ndim > 0
    if kind is list or kind is tuple:
        return True
    if isinstance(value, (np.ndarray, list, tuple)):
        return isinstance(value, (list, tuple)) or value.ndim > 0
    if isinstance(value, (str, bytes, int, float, np.generic)):
        return False
    return np.ndim(value) > 0


class Table:
    """Buffered columns of one table, kept as Python lists until written."""

    def __init__(self, name: str, schema: dict[str, pa.DataType]):
        self.name, self.schema = name, pa.schema(list(schema.items()))
        self._columns: dict[str, list] = {col: [] for col in schema}
        self.rows = 0

    def append(self, **row: object) -> None:
        """Add one row given as column=value."""
        if row.keys() != self._columns.keys():
            self._refuse(row)
        for col, value in row.items():
            self._columns[col].append(value)
        self.rows += 1

    def extend(self, **columns) -> None:
        """Add many rows given as column=array or list (same length; scalars are repeated)."""
        if columns.keys() != self._columns.keys():
            self._refuse(columns)
        kinds = [(col, v, _is_column(v)) for col, v in columns.items()]
        n = next((len(v) for _, v, is_col in kinds if is_col), 1)
        buffers = self._columns
        for col, values, is_col in kinds:
            if not is_col:
                buffers[col].extend([values] * n)
            else:
                buffers[col].extend(values.tolist() if isinstance(values, np.ndarray) else values)
        self.rows += n

    def _refuse(self, row: dict) -> None:
        raise KeyError(f"table {self.name}: columns {sorted(row)} != {sorted(self._columns)}")

    def to_arrow(self) -> pa.Table:
        """All rows as one Arrow table with the declared schema."""
        arrays = [pa.array(self._columns[f.name], type=f.type) for f in self.schema]
        return pa.Table.from_arrays(arrays, schema=self.schema)


class Recorder:
    """All tables of one run, written together at the end."""

    def __init__(self):
        self.tables: dict[str, Table] = {}

    def table(self, name: str, schema: dict[str, pa.DataType]) -> Table:
        """Declare (or get) a table."""
        if name not in self.tables:
            self.tables[name] = Table(name, schema)
        return self.tables[name]

    def write(self, folder: Path) -> None:
        """Write every table as `<name>.parquet`."""
        for name, table in self.tables.items():
            pq.write_table(table.to_arrow(), folder / f"{name}.parquet")


def write_summary(folder: Path, summary: dict[str, object]) -> None:
    """summary.json: flat keys, documented in README."""
    (folder / "summary.json").write_text(json.dumps(summary, indent=2, sort_keys=False) + "\n")
