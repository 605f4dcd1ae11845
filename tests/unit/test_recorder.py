import subprocess
import sys

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from desim.recorder import Coded, Recorder


def test_rows_and_columns_mix_and_round_trip(tmp_path):
    rec = Recorder()
    t = rec.table("messages", {"time_s": pa.float64(), "sender": pa.string(), "bytes": pa.int32()})
    t.append(time_s=0.1, sender="a", bytes=40)
    t.extend(time_s=np.array([0.2, 0.3]), sender=["b", "c"], bytes=np.array([41, 42]))
    t.append(time_s=0.4, sender="d", bytes=43)
    t.extend(time_s=np.array([0.5, 0.6]), sender="e", bytes=44)  # scalars broadcast
    rec.write(tmp_path)
    got = pq.read_table(tmp_path / "messages.parquet")
    assert got.schema.field("bytes").type == pa.int32()
    assert got.column("time_s").to_pylist() == [0.1, 0.2, 0.3, 0.4, 0.5, 0.6]
    assert got.column("sender").to_pylist() == ["a", "b", "c", "d", "e", "e"]
    assert t.rows == 6


def test_empty_table_keeps_its_typed_columns(tmp_path):
    rec = Recorder()
    rec.table("collisions", {"time_s": pa.float64(), "collider": pa.string()})
    rec.write(tmp_path)
    got = pq.read_table(tmp_path / "collisions.parquet")
    assert got.num_rows == 0 and got.schema.names == ["time_s", "collider"]


def test_wrong_columns_are_refused():
    t = Recorder().table("x", {"a": pa.int64()})
    with pytest.raises(KeyError):
        t.append(b=1)


def test_extend_repeats_every_kind_of_scalar():
    schema = {"a": pa.float64(), "b": pa.string(), "c": pa.int64(), "d": pa.float64(), "e": pa.bool_()}
    t = Recorder().table("x", schema)
    t.extend(a=np.float64(1.5), b=None, c=[1, 2, 3], d=np.float32(2.0), e=np.bool_(True))
    t.extend(a=(0.5,), b="s", c=np.int8(4), d=0.25, e=False)
    t.extend(a=1.0, b="only", c=5, d=None, e=True)  # all scalars: one row
    assert t.rows == 5
    got = t.to_arrow()
    assert got.column("a").to_pylist() == [1.5, 1.5, 1.5, 0.5, 1.0]
    assert got.column("b").to_pylist() == [None, None, None, "s", "only"]
    assert got.column("c").to_pylist() == [1, 2, 3, 4, 5]
    assert got.column("d").to_pylist() == [2.0, 2.0, 2.0, 0.25, None]
    assert got.column("e").to_pylist() == [True, True, True, False, True]


def test_coded_and_repeated_chunks_give_the_bytes_of_python_values(tmp_path):
    """Codes, merged repeats, lists with nulls and arrays convert to the values (and Parquet bytes) of one
    pa.array of the whole column's Python values; codes keep their value as their sequence grows."""
    names = ["v0", "v1"]
    schema = {"who": pa.string(), "x": pa.float64(), "k": pa.int16(), "what": pa.string()}
    rec = Recorder()
    t = rec.table("t", schema)
    t.extend(who="", x=None, k=3, what="tx")
    t.extend(who=Coded(np.array([1, 0]), names), x=np.array([0.5, np.nan]), k=3, what="rx")
    names.append("v2")
    t.append(who="v9", x=1.5, k=4, what="tx")
    t.extend(who=Coded(np.array([2, 2, 0]), names), x=np.array([1.0, 2.0, 3.0]), k=4, what="rx")
    t.extend(
        who=["a", None], x=[None, 2.5], k=np.array([7, 8]), what=Coded(np.array([0, 1], np.int8), ("p", "q"))
    )
    expected = {
        "who": ["", "v1", "v0", "v9", "v2", "v2", "v0", "a", None],
        "x": [None, 0.5, float("nan"), 1.5, 1.0, 2.0, 3.0, None, 2.5],
        "k": [3, 3, 3, 4, 4, 4, 4, 7, 8],
        "what": ["tx", "rx", "rx", "tx", "rx", "rx", "rx", "p", "q"],
    }
    got = t.to_arrow()
    plain = pa.table({c: pa.array(v, type=schema[c]) for c, v in expected.items()})
    assert got.drop_columns(["x"]).equals(plain.drop_columns(["x"]))  # x has a NaN: compared as bytes
    pq.write_table(got, tmp_path / "got.parquet")
    pq.write_table(plain, tmp_path / "plain.parquet")
    assert (tmp_path / "got.parquet").read_bytes() == (tmp_path / "plain.parquet").read_bytes()


def _pq_bytes(array: pa.Array, path) -> bytes:
    pq.write_table(pa.table({"c": array}), path)
    return path.read_bytes()


@pytest.mark.parametrize(
    ("values", "type_"),
    [
        (np.arange(-50, 50), pa.int16()),  # cast by Arrow
        (np.arange(10, dtype=np.int8), pa.int64()),
        (np.array([0.5, np.nan, -np.inf, 1e300]), pa.float64()),
        (np.array([1.0, 2.0]), pa.int32()),  # integral floats into an int column
        (np.random.default_rng(3).random(37) < 0.5, pa.bool_()),  # bits not a multiple of 8
        (["a", "", "é", "v12"], pa.string()),
        (["a", None], pa.string()),
        ([None, None], pa.float64()),
        ([], pa.int32()),
        ([1.5, float("nan")], pa.float64()),
        ([3, -4], pa.int16()),
        ([True, False, True], pa.bool_()),
        ([1.5, None, 2.0], pa.float64()),
        ([None, 3, -2], pa.int16()),
        ([True, None, False] * 5, pa.bool_()),
        ([None, "é", "b"] * 4, pa.string()),
        ([1, 2.5], pa.float64()),  # mixed: pa.array's own conversion
    ],
)
def test_columns_built_on_buffers_are_pa_arrays_values(tmp_path, values, type_):
    """The recorder builds Arrow arrays on numpy buffers (and string buffers) instead of pa.array (which
    imports pandas on its first call): the same type, nulls and Parquet bytes as pa.array gives."""
    rec = Recorder()
    t = rec.table("t", {"c": type_})
    t.extend(c=values if isinstance(values, np.ndarray) else list(values))
    if not len(values):
        t.extend(c=[])
    got, expected = t.to_arrow().column("c").combine_chunks(), pa.array(values, type=type_)
    assert got.type == expected.type and got.null_count == expected.null_count
    assert _pq_bytes(got, tmp_path / "a.parquet") == _pq_bytes(expected, tmp_path / "b.parquet")


def test_an_out_of_range_value_is_refused_as_pa_array_refuses_it():
    t = Recorder().table("t", {"c": pa.int16()})
    t.extend(c=np.array([1, 40_000]))
    with pytest.raises(pa.ArrowInvalid):
        t.to_arrow()


def test_writing_tables_does_not_import_pandas(tmp_path):
    """pa.array imports pandas on its first call (~0.3 s of a process): a run's tables are written
    without it."""
    code = f"""
import sys
import subprocess
import sys

import numpy as np
import pyarrow as pa
from desim.recorder import Coded, Recorder
from pathlib import Path
rec = Recorder(Path({str(tmp_path)!r}))
t = rec.table("t", {{"s": pa.string(), "x": pa.float64(), "k": pa.int16(), "b": pa.bool_()}})
for i in range(3):
    t.extend(s=Coded(np.array([0, 1]), ["a", "b"]), x=np.array([0.5, np.nan]), k=np.array([1, 2]),
             b=np.array([True, False]))
    t.append(s="c", x=None, k=3, b=False)
    t.extend(s="d", x=1.0, k=4, b=True)
rec.close()
print("pandas" in sys.modules)
"""
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"
