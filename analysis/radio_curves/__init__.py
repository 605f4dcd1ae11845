"""Radio curves of a scenario (`desim radio SCENARIO`): reception probability and mean received power
against distance for each DSRC channel's configured models, and the airtime of each message class.

    curves.py   one channel's isolated-frame reception probability (closed form or Monte Carlo)
    airtime.py  airtimes of a typical BSM and of superframes of 0..50 objects
    report.py   the CSV files, radio.png and the summary `desim radio` prints
"""

from analysis.radio_curves.airtime import airtimes
from analysis.radio_curves.curves import (
    channel_curves,
    effective_threshold_dbm,
    first_below,
    has_closed_form,
    stays_below,
)
from analysis.radio_curves.report import describe_channel, write_radio_report

__all__ = [
    "airtimes",
    "channel_curves",
    "describe_channel",
    "effective_threshold_dbm",
    "first_below",
    "has_closed_form",
    "stays_below",
    "write_radio_report",
]
