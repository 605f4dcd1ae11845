"""Streaming recorder (row groups), the record level, the bounded stale filter and the config key."""

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from desim.config import load_scenario
from desim.errors import ConfigError
from desim.net import reception_stats
from desim.net.delivery import FORGET_AFTER_S, StaleFilter
from desim.net.frames import OUTCOMES
from desim.net.reception_stats import LatencyHistograms, histogram_quantile_s
from desim.net.record_level import RecordLevel
from desim.recorder import Recorder
from tests.golden.golden import content_digest

SCHEMA = {"i": pa.int64(), "x": pa.float64(), "s": pa.string(), "k": pa.int16(), "b": pa.bool_()}


def _fill(recorder: Recorder) -> None:
    t = recorder.table("t", SCHEMA)
    rng = np.random.default_rng(3)
    for j in range(40):
        t.append(i=j, x=None if j % 3 else float("nan"), s=f"tx{j}", k=j % 7, b=True)
        n = int(rng.integers(0, 9))
        x = rng.normal(size=n)
        x[::2] = np.nan
        t.extend(i=np.arange(n) + 1000 * j, x=x, s=[f"r{v}" for v in range(n)], k=np.int16(2), b=x > 0)


def test_row_groups_read_back_identical_to_an_in_memory_write(tmp_path):
    streamed, memory = Recorder(tmp_path / "s", flush_rows=25), Recorder()
    (tmp_path / "s").mkdir()
    _fill(streamed)
    _fill(memory)
    streamed.close()
    (tmp_path / "m").mkdir()
    memory.write(tmp_path / "m")
    file = pq.ParquetFile(tmp_path / "s" / "t.parquet")
    assert file.num_row_groups > 5
    got, want = pq.read_table(tmp_path / "s" / "t.parquet"), pq.read_table(tmp_path / "m" / "t.parquet")
    assert got.schema == want.schema and got.num_rows == want.num_rows
    assert content_digest(got) == content_digest(want)


def test_an_empty_table_is_written_with_typed_columns(tmp_path):
    rec = Recorder(tmp_path)
    rec.table("empty", SCHEMA)
    rec.close()
    table = pq.read_table(tmp_path / "empty.parquet")
    assert table.num_rows == 0 and table.schema == pa.schema(list(SCHEMA.items()))


def test_a_failed_run_keeps_the_flushed_row_groups_readable(tmp_path):
    rec = Recorder(tmp_path, flush_rows=10)
    t = rec.table("t", {"a": pa.int64()})
    for start in (0, 5, 10):  # the first two make a row group of 10, the third stays in the buffer
        t.extend(a=np.arange(start, start + 5))
    rec.abort()
    assert pq.read_table(tmp_path / "t.parquet")["a"].to_pylist() == list(range(10))


def test_the_sample_keeps_about_one_in_n_messages_deterministically():
    level = RecordLevel(level="sample", sample_one_in=10)
    kept = [level.keeps(m) for m in range(100_000)]
    assert kept == [level.keeps(m) for m in range(100_000)]
    assert abs(sum(kept) - 10_000) < 4 * np.sqrt(100_000 * 0.1 * 0.9)
    assert all(RecordLevel(level="all").keeps(m) for m in range(100))
    assert not any(RecordLevel(level="none").keeps(m) for m in range(100))


def test_the_sample_of_many_ids_at_once_is_the_sample_of_each():
    ids = [*range(50_000), 2**40 + 17, 2**62 + 5, 2**63 - 1]
    for level in (
        RecordLevel(level="sample", sample_one_in=7),
        RecordLevel(level="all"),
        RecordLevel(level="none"),
    ):
        assert level.keeps_all(ids).tolist() == [level.keeps(m) for m in ids]


def test_a_bad_record_level_is_a_one_line_error_naming_the_field_and_the_allowed_values():
    with pytest.raises(ConfigError) as exc:
        load_scenario("lane_change/setting1", ["output.receptions='some'"])
    message = str(exc.value)
    assert "\n" not in message and "output.receptions" in message
    assert "'all', 'sample' or 'none'" in message


def test_histogram_quantiles_are_within_one_bin_of_the_exact_ones():
    values = np.random.default_rng(1).lognormal(np.log(2e-3), 0.5, 50_000)
    h = LatencyHistograms()
    key = ("bsm", False, "dsrc", 178, "")
    h.add(key, "end_to_end", values)
    for q in (0.5, 0.95, 0.99):
        assert histogram_quantile_s([h.counts[(key, "end_to_end")]], q) == pytest.approx(
            np.quantile(values, q), rel=0.047
        )


def test_the_stale_filter_reuses_the_slots_of_devices_that_left():
    stale = StaleFilter()
    for device in range(2_000):  # one device at a time on the road with device 0... never more than 3
        t_s = float(device)
        assert stale.accept("bsm", device, np.array([0, device + 1]), t_s, "full").all()
        assert not stale.accept("bsm", device, np.array([0]), t_s, "full").any()  # same generation: stale
        stale.forget(device, t_s)
    assert stale._n_slots <= FORGET_AFTER_S + 4


def test_aggregates_count_what_array_binning_counts():
    """Receptions and latencies added in many small batches (scalars among them) give the counts of
    binning them all at once with numpy's floor and searchsorted: out-of-range, infinite, NaN and negative
    values, values on the bin edges, and a latency key with no finite value (no key)."""
    rng = np.random.default_rng(3)
    batches = [
        (rng.uniform(-5, 12_000, 50), rng.integers(0, 4, 50).astype(np.int8), rng.exponential(1e-3, 50))
        for _ in range(40)
    ]
    batches[3][0][:5] = [np.inf, -np.inf, np.nan, 50.0, 9_950.0]  # edges, and the unknown-distance bin
    batches[4][2][:5] = [np.nan, np.inf, -1e-3, 0.0, reception_stats.LATENCY_EDGES_S[7]]
    counts, histograms = reception_stats.ReceptionCounts(), reception_stats.LatencyHistograms()
    key, cell = ("bsm", False, "dsrc", 178, ""), ("superframe", False, "cellular", 0, "")
    for d, outcome, latency in batches:
        counts.add(key, d, outcome)
        counts.add(cell, None, outcome)
        histograms.add(key, "end_to_end", latency)
        histograms.add(key, "access", float(latency[0]))
    histograms.add(key, "host", np.array([np.nan, np.inf]))
    d, outcome, latency = (np.concatenate(column) for column in zip(*batches, strict=True))
    n_out = len(OUTCOMES)
    bins = reception_stats.DISTANCE_BINS
    rows = np.minimum(np.floor(np.maximum(d, 0.0) / reception_stats.DISTANCE_BIN_M), bins - 1)
    rows = np.where(np.isfinite(d), rows, bins).astype(np.int64)
    expected = np.bincount(rows * n_out + outcome, minlength=(bins + 1) * n_out)
    assert np.array_equal(counts.counts[key], expected)
    assert counts.counts[cell].sum() == len(d) and counts.counts[cell][bins * n_out :].sum() == len(d)
    edges = reception_stats.LATENCY_EDGES_S
    finite = latency[np.isfinite(latency)]
    bins_s = np.searchsorted(edges, np.maximum(finite, 0.0), side="right") - 1
    assert np.array_equal(histograms.counts[(key, "end_to_end")], np.bincount(bins_s, minlength=len(edges)))
    first = np.array([b[2][0] for b in batches])
    first = first[np.isfinite(first)]
    access = np.bincount(
        np.searchsorted(edges, np.maximum(first, 0.0), side="right") - 1, minlength=len(edges)
    )
    assert np.array_equal(histograms.counts[(key, "access")], access)
    assert (key, "host") not in histograms.counts


def test_latency_bins_are_searchsorted_bins_on_every_edge_and_across_all_decades():
    """Every bin edge, the floats either side of it and log-uniform latencies from 10 ns to 1,000 s fall
    in the bins np.searchsorted gives (the binning guesses a bin from log10 and then moves to it)."""
    edges = reception_stats.LATENCY_EDGES_S
    rng = np.random.default_rng(11)
    values = np.concatenate(
        (edges, np.nextafter(edges, -np.inf), np.nextafter(edges, np.inf), 10 ** rng.uniform(-8, 3, 20_000))
    )
    histograms = reception_stats.LatencyHistograms()
    histograms.add(("bsm", False, "dsrc", 178, ""), "host", values)
    bins_s = np.searchsorted(edges, np.maximum(values, 0.0), side="right") - 1
    expected = np.bincount(bins_s, minlength=len(edges))
    assert np.array_equal(histograms.counts[(("bsm", False, "dsrc", 178, ""), "host")], expected)


def test_heard_bsms_keep_only_recent_senders_and_every_fresh_one():
    from types import SimpleNamespace

    from desim.messages.heard_bsms import KEEP_S, HeardBsms

    heard = HeardBsms(lambda receiver: True, simulated=False)
    fields = {"x_m": 1.0, "y_m": 2.0, "speed_mps": 3.0, "heading_rad": 0.0, "length_m": 5.0, "width_m": 1.8}
    sent_s = {}
    for step in range(600):  # 60 s at 10 Hz; a new TemporaryID every step, each heard once
        t_s = sent_s[step] = step / 10
        message = SimpleNamespace(decoded={"id": step, "t_s": t_s, **fields}, simulated=False)
        heard("av0", message, t_s)
        fresh = {k for k, v in heard.of("av0").items() if t_s - v.t_s <= 0.3}  # the consumers' rule
        assert fresh == {k for k, sent in sent_s.items() if t_s - sent <= 0.3}
        assert len(fresh) >= min(step + 1, 3)
    assert len(heard.of("av0")) <= 2 * KEEP_S * 10 + 1


def test_stale_filter_forgets_the_vehicles_of_simulated_bsms_no_longer_heard():
    """Simulated BSMs name vehicles without devices: their state goes FORGET_AFTER_S after their last one."""
    stale = StaleFilter()
    for k in range(1_000):  # a new reported vehicle every second, each heard for 2 s
        t_s = float(k)
        for key, t_gen_s in ((f"v{k}", t_s), (f"v{k - 1}", t_s)):
            assert stale.accept_keyed(key, np.array([0, 1]), t_gen_s, "full").all()
        assert not stale.accept_keyed(f"v{k}", np.array([0]), t_s, "full").any()  # same generation: stale
    assert len(stale._keyed) <= 2 * FORGET_AFTER_S + 2


def test_host_latencies_drawn_ahead_are_the_draws_one_call_at_a_time():
    """Takes of 0..5000 values (past a block's end, longer than a block) give what a draw per take gives."""
    import radio_models
    from desim.net.delivery import DRAW_BLOCK, DrawsAhead

    model = radio_models.create("shifted_gamma")
    sizes = [int(n) for n in np.random.default_rng(2).integers(0, 60, 400)] + [DRAW_BLOCK + 7, 0, 3]
    ahead, rng = DrawsAhead(model, np.random.default_rng(9)), np.random.default_rng(9)
    for n in sizes:
        assert np.array_equal(ahead.take(n), model.sample_s(n, rng))
