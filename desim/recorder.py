"""Columnar buffers of a run -> Parquet tables streamed in row groups, and the flat summary.json.

A table is declared with its schema, so an empty table is still written with typed columns.
Rows are appended one at a time or as whole columns (arrays, one call per event). With a folder, each
time a table's buffer holds `flush_rows` rows they are written out as one Parquet row group, so memory
stays bounded whatever the simulated duration (DESIGN: bounded memory), and the file's bytes depend on
the rows only, not on how they were added; `close()` writes what is left. A table that never reached
`flush_rows` is written in one piece at close, as `pyarrow.parquet.write_table` would (same bytes as
an in-memory write). Only string columns are dictionary-encoded (`parquet_options`): floats and ids
rarely repeat, and trying a dictionary on them before falling back doubled the write time of `messages`
and made it ~15 % larger (measured on 64 Ki rows, pyarrow 23). Only numeric columns get min/max
statistics: a string column's took about half of the write time of `messages` (330k rows: 200 -> 110 ms)
and prune no row group here, as every row group holds rows of every class, event and vehicle.

Buffers keep what they are given, not one Python object per value: a numpy array stays one array
(copied: the caller may reuse it), an Arrow array stays as it is (for columns with nulls built in
bulk), a scalar repeated down the rows is kept once with its count, codes into a list of values
(Coded: device indices, outcome codes) stay codes, and single rows go into one list per column. A
column is turned into an Arrow array only at a flush.
"""

import json
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

FLUSH_ROWS = 65_536
"""Rows buffered per table before a row group is written (our choice: 64 Ki rows of the widest table,
`messages`, take ~10 MB in buffers and make row groups big enough for fast reads)."""


def parquet_options(schema: pa.Schema) -> dict[str, object]:
    """Parquet writer options of a table: a dictionary for its string columns, statistics for the others
    (module docstring)."""
    strings = [f.name for f in schema if pa.types.is_string(f.type)]
    return {"use_dictionary": strings, "write_statistics": [f.name for f in schema if f.name not in strings]}


_SCALAR_TYPES = frozenset((str, bytes, int, float, bool, type(None), np.float64, np.int64, np.bool_))
"""Types that are always a value repeated down the rows (checked by identity: the common case)."""


def _is_column(value) -> bool:
    """A column (array, list, tuple), not a scalar repeated down the rows (np.ndim with fast paths)."""
    kind = type(value)
    if kind in _SCALAR_TYPES:
        return False
    if kind is np.ndarray:
        return value.ndim > 0
    if kind is list or kind is tuple or kind is Coded or isinstance(value, pa.Array):
        return True
    if isinstance(value, (np.ndarray, list, tuple)):
        return isinstance(value, (list, tuple)) or value.ndim > 0
    if isinstance(value, (str, bytes, int, float, np.generic)):
        return False
    return np.ndim(value) > 0


class _Repeat:
    """A scalar repeated down `n` rows (kept once in the buffer)."""

    __slots__ = ("value", "n")

    def __init__(self, value, n: int):
        self.value, self.n = value, n


class Coded:
    """Column values given as integer codes into an append-only sequence of values (device indices into
    DeviceTable.ids, outcome codes into OUTCOMES): one Arrow take per flush instead of a Python object per
    row. The sequence may grow between the extend and the flush; codes already given keep their value."""

    __slots__ = ("codes", "values")

    def __init__(self, codes: np.ndarray, values: Sequence):
        self.codes, self.values = codes, values

    def __len__(self) -> int:
        return len(self.codes)


_NUMPY_TYPES = frozenset(
    (pa.int8(), pa.int16(), pa.int32(), pa.int64(), pa.uint8(), pa.uint16(), pa.uint32(), pa.uint64(),
     pa.float32(), pa.float64())
)  # fmt: skip
"""Arrow types whose values are a numpy array's bytes as they are."""


def _numeric_array(values: np.ndarray, type_: pa.DataType) -> pa.Array:
    """An Arrow array of `type_` on a numpy array's buffer (bools packed to bits), cast by Arrow (safe:
    an out-of-range value raises) when the dtype differs; pa.array (which imports pandas on its first
    call, ~0.3 s of a process) only for what that cannot take."""
    values = np.ascontiguousarray(values)
    try:
        if values.dtype == np.bool_:
            bits = pa.py_buffer(np.packbits(values, bitorder="little"))
            array = pa.Array.from_buffers(pa.bool_(), len(values), [None, bits])
        else:
            source = pa.from_numpy_dtype(values.dtype)
            if source not in _NUMPY_TYPES:
                raise TypeError(values.dtype)
            array = pa.Array.from_buffers(source, len(values), [None, pa.py_buffer(values)])
        return array if array.type == type_ else array.cast(type_)
    except (pa.ArrowInvalid, pa.ArrowTypeError, pa.ArrowNotImplementedError, TypeError):
        try:
            return pa.array(values, type=type_)
        except (pa.ArrowInvalid, pa.ArrowTypeError, TypeError):
            return pa.array(values.tolist(), type=type_)


def _python_array(values: list, type_: pa.DataType) -> pa.Array:
    """An Arrow array of Python values, None as null: strings straight into a string array's buffers,
    floats, ints or bools of one kind through numpy (`_numeric_array`); anything else by pa.array."""
    kinds = set(map(type, values))
    missing = type(None) in kinds
    kinds.discard(type(None))
    if not kinds:
        return pa.nulls(len(values), type_)
    given = values
    if missing:
        present = np.fromiter((v is not None for v in values), bool, len(values))
        fill = "" if kinds == {str} else False if kinds == {bool} else 0
        values = [fill if v is None else v for v in values]
    if type_ == pa.string() and kinds == {str}:
        data = [v.encode() for v in values]
        ends = np.cumsum(np.fromiter(map(len, data), np.int64, len(data)))
        if ends[-1] >= 2**31:  # past a string array's int32 offsets
            return pa.array(given, type=type_)
        offsets = np.zeros(len(data) + 1, np.int32)
        offsets[1:] = ends
        buffers = [pa.py_buffer(offsets), pa.py_buffer(b"".join(data))]
    elif (type_ in _NUMPY_TYPES and (kinds == {float} or kinds == {int})) or (
        type_ == pa.bool_() and kinds == {bool}
    ):
        buffers = _numeric_array(np.array(values), type_).buffers()[1:]
    else:
        return pa.array(given, type=type_)
    validity = pa.py_buffer(np.packbits(present, bitorder="little")) if missing else None
    return pa.Array.from_buffers(type_, len(values), [validity, *buffers])


class _Pools:
    """The values of a column's chunks gathered into a few pools (one per numeric dtype, one list of
    Python values, one per Coded sequence), with each chunk's position in the pools' concatenation."""

    def __init__(self):
        self.numeric: dict[np.dtype, list[np.ndarray]] = {}
        self.numeric_n: dict[np.dtype, int] = {}
        self.python: list = []
        self.coded: dict[int, Sequence] = {}
        self.pieces: list[tuple[str, object, int]] = []
        """Per chunk: (pool kind, pool key, position in that pool) or ("coded", key, codes)."""

    def add(self, chunk) -> int:
        """Gather one chunk; returns its number of rows."""
        kind = type(chunk)
        if kind is np.ndarray and chunk.dtype.kind in "biuf":
            key = chunk.dtype
            start = self.numeric_n.get(key, 0)
            self.numeric.setdefault(key, []).append(chunk)
            self.numeric_n[key] = start + len(chunk)
            self.pieces.append(("numeric", key, start))
            return len(chunk)
        if kind is Coded:
            self.coded[id(chunk.values)] = chunk.values
            self.pieces.append(("coded", id(chunk.values), chunk.codes))
            return len(chunk.codes)
        start = len(self.python)
        if kind is _Repeat:
            self.python.append(chunk.value)
            self.pieces.append(("repeat", None, start))
            return chunk.n
        self.python.extend(chunk if kind is list else chunk.tolist())
        self.pieces.append(("python", None, start))
        return len(self.python) - start

    def arrays(self, type_: pa.DataType) -> tuple[list[pa.Array], dict[tuple, int]]:
        """The pools as Arrow arrays of `type_`, and each pool's offset in their concatenation."""
        arrays, offsets, at = [], {}, 0
        pools = [(("numeric", k), _numeric_array(np.concatenate(v), type_)) for k, v in self.numeric.items()]
        pools.append((("python", None), _python_array(self.python, type_)))
        pools += [(("coded", k), _python_array(list(v), type_)) for k, v in self.coded.items()]
        for key, array in pools:
            offsets[key] = at
            at += len(array)
            arrays.append(array)
        return arrays, offsets


def column_array(chunks: list, type_: pa.DataType) -> pa.Array:
    """One Arrow array of `type_` from a column's buffered chunks (numpy arrays, Arrow arrays, lists,
    _Repeat, Coded).

    Numeric arrays alone are concatenated and converted at once; Arrow arrays are concatenated with the
    runs of other chunks between them. Otherwise the chunks' values are gathered into a few pools,
    converted once each, and the column is one Arrow take from them: the same values (and Parquet bytes)
    as pa.array of the whole column's Python values, at C speed.
    """
    if any(isinstance(c, pa.Array) for c in chunks):
        parts, run = [], []
        for c in [*chunks, None]:
            if c is None or isinstance(c, pa.Array):
                if run:
                    parts.append(column_array(run, type_))
                    run = []
                if c is not None:
                    parts.append(c if c.type == type_ else c.cast(type_))
            else:
                run.append(c)
        return pa.concat_arrays(parts)
    if chunks and all(type(c) is np.ndarray and c.dtype.kind in "biuf" for c in chunks):
        return _numeric_array(np.concatenate(chunks), type_)
    pools = _Pools()
    lengths = np.fromiter((pools.add(c) for c in chunks), dtype=np.int64, count=len(chunks))
    arrays, offsets = pools.arrays(type_)
    index = np.empty(int(lengths.sum()), dtype=np.int64)
    row = 0
    for (kind, key, where), n in zip(pools.pieces, lengths.tolist(), strict=True):
        if kind == "coded":
            index[row : row + n] = where
            index[row : row + n] += offsets[("coded", key)]
        elif kind == "repeat":
            index[row : row + n] = offsets[("python", None)] + where
        else:
            start = offsets[(kind, key if kind == "numeric" else None)] + where
            index[row : row + n] = np.arange(start, start + n)
        row += n
    return pa.concat_arrays(arrays).take(_numeric_array(index, pa.int64()))


class Table:
    """Buffered columns of one table; with a `path`, flushed there in row groups of `flush_rows` rows."""

    def __init__(
        self,
        name: str,
        schema: dict[str, pa.DataType],
        path: Path | None = None,
        flush_rows: int = FLUSH_ROWS,
    ):
        self.name, self.schema = name, pa.schema(list(schema.items()))
        self.path, self.flush_rows = path, flush_rows
        self._chunks: dict[str, list] = {col: [] for col in schema}
        self._rows_list: dict[str, list] | None = None
        """The list chunk single rows go into (the last chunk of each column), None after another chunk."""
        self._writer: pq.ParquetWriter | None = None
        self.rows = 0
        """Rows added so far (flushed or not)."""
        self.buffered = 0
        """Rows in the buffer (not yet written)."""

    def append(self, **row: object) -> None:
        """Add one row given as column=value."""
        if row.keys() != self._chunks.keys():
            self._refuse(row)
        lists = self._rows_list
        if lists is None:
            lists = self._rows_list = {col: [] for col in self._chunks}
            for col, chunks in self._chunks.items():
                chunks.append(lists[col])
        for col, value in row.items():
            lists[col].append(value)
        self._added(1)

    def extend(self, **columns) -> None:
        """Add many rows given as column=array or list (same length; scalars are repeated; all scalars:
        one row). A scalar equal to the one repeated just above it lengthens that repeat (rows written
        one extend at a time, e.g. a transmission and its receptions, share most of their columns)."""
        if columns.keys() != self._chunks.keys():
            self._refuse(columns)
        n = next((len(v) for v in columns.values() if type(v) not in _SCALAR_TYPES and _is_column(v)), 1)
        self._rows_list = None
        buffers = self._chunks
        for col, values in columns.items():
            kind, chunks = type(values), buffers[col]
            if kind in _SCALAR_TYPES or not _is_column(values):
                last = chunks[-1] if chunks else None
                if type(last) is _Repeat and type(last.value) is kind and last.value == values:
                    last.n += n
                else:
                    chunks.append(_Repeat(values, n))
            elif kind is np.ndarray:
                chunks.append(values.copy())
            elif kind is Coded:
                chunks.append(Coded(values.codes.copy(), values.values))
            elif isinstance(values, pa.Array):
                chunks.append(values)
            else:
                chunks.append(list(values))
        self._added(n)

    def _added(self, n: int) -> None:
        self.rows += n
        self.buffered += n
        if self.path is not None and self.buffered >= self.flush_rows:
            self._flush_groups()

    def _refuse(self, row: dict) -> None:
        raise KeyError(f"table {self.name}: columns {sorted(row)} != {sorted(self._chunks)}")

    def to_arrow(self) -> pa.Table:
        """The buffered rows (all rows if nothing was flushed yet) as one Arrow table with the schema."""
        arrays = [column_array(self._chunks[f.name], f.type) for f in self.schema]
        return pa.Table.from_arrays(arrays, schema=self.schema)

    def _flush_groups(self) -> None:
        """Write row groups of exactly `flush_rows` rows while the buffer holds that many; the rest
        stays in the buffer (as Arrow arrays)."""
        if self._writer is None:
            self._writer = pq.ParquetWriter(self.path, self.schema, **parquet_options(self.schema))
        table, at = self.to_arrow(), 0
        while self.buffered - at >= self.flush_rows:
            self._writer.write_table(table.slice(at, self.flush_rows))
            at += self.flush_rows
        rest = table.slice(at)
        self._empty()
        if rest.num_rows:
            for name, column in zip(rest.column_names, rest.columns, strict=True):
                self._chunks[name].append(column.combine_chunks())
            self.buffered = rest.num_rows

    def close(self) -> None:
        """Write what is left: in one piece if nothing was flushed (an empty table too), else the last
        row group, then close the file."""
        if self._writer is None:
            pq.write_table(self.to_arrow(), self.path, **parquet_options(self.schema))
        else:
            if self.buffered:
                self._writer.write_table(self.to_arrow())
            self._writer.close()
            self._writer = None
        self._empty()

    def abort(self) -> None:
        """Close the file without writing the buffer (a failed run): the flushed row groups stay a
        readable Parquet file."""
        if self._writer is not None:
            self._writer.close()
            self._writer = None
        self._empty()

    def _empty(self) -> None:
        self._chunks = {col: [] for col in self._chunks}
        self._rows_list, self.buffered = None, 0


class Recorder:
    """All tables of one run: streamed into `folder` as `<name>.parquet`, or kept in memory (folder None,
    for tests and in-process uses that read `Table.to_arrow()`)."""

    def __init__(self, folder: Path | None = None, flush_rows: int = FLUSH_ROWS):
        self.folder, self.flush_rows = folder, flush_rows
        self.tables: dict[str, Table] = {}

    def table(self, name: str, schema: dict[str, pa.DataType]) -> Table:
        """Declare (or get) a table."""
        if name not in self.tables:
            path = None if self.folder is None else Path(self.folder) / f"{name}.parquet"
            self.tables[name] = Table(name, schema, path, self.flush_rows)
        return self.tables[name]

    def close(self) -> None:
        """Write the rest of every table and close the files."""
        for table in self.tables.values():
            table.close()

    def abort(self) -> None:
        """Close every file that was opened, keeping only what was flushed (a failed run)."""
        for table in self.tables.values():
            table.abort()

    def write(self, folder: Path) -> None:
        """Write every table as `<folder>/<name>.parquet` in one piece (an in-memory recorder)."""
        for name, table in self.tables.items():
            pq.write_table(
                table.to_arrow(), Path(folder) / f"{name}.parquet", **parquet_options(table.schema)
            )


def write_summary(folder: Path, summary: dict[str, object]) -> None:
    """summary.json: flat keys, documented in README."""
    (folder / "summary.json").write_text(json.dumps(summary, indent=2, sort_keys=False) + "\n")
