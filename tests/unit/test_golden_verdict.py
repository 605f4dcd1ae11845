"""The golden check's verdict: strict on a platform the reference knows, skipped on one it does not."""

from tests.golden import golden

SAVED = {"platform A": {"case": {"t.parquet:bytes": "a1", "summary.json": "s1"}}}


def test_outputs_of_a_saved_platform_pass_on_any_platform(monkeypatch):
    monkeypatch.setattr(golden, "platform", lambda: "platform B")
    assert golden.verdict("case", {"t.parquet:bytes": "a1", "summary.json": "s1"}, SAVED) == ("pass", [])


def test_a_difference_fails_on_a_saved_platform(monkeypatch):
    monkeypatch.setattr(golden, "platform", lambda: "platform A")
    outcome, lines = golden.verdict("case", {"t.parquet:bytes": "a2", "summary.json": "s1"}, SAVED)
    assert (outcome, lines) == ("fail", ["differs: t.parquet:bytes"])


def test_a_difference_on_an_unsaved_platform_is_unknown_and_says_how_to_add_it(monkeypatch):
    monkeypatch.setattr(golden, "platform", lambda: "platform B")
    outcome, lines = golden.verdict("case", {"t.parquet:bytes": "a2", "summary.json": "s1"}, SAVED)
    assert outcome == "unknown" and len(lines) == 1
    assert "platform B" in lines[0] and "platform A" in lines[0] and "save --add" in lines[0]


def test_a_case_missing_from_the_reference_fails_where_the_platform_is_saved(monkeypatch):
    monkeypatch.setattr(golden, "platform", lambda: "platform A")
    assert golden.verdict("other", {"summary.json": "s1"}, SAVED) == ("fail", ["missing: case other"])
