"""The slotted EDCA MAC (desim.net.edca) and the energy-sum CCA (desim.net.cca) on the real kernel
and medium (tests.unit.net.harness): hand-worked timings, same-slot collisions, Bianchi's model."""

import numpy as np
import pytest
from scipy.stats import binom

from benchmarks.validation.mac_bianchi import saturated_collision_share
from desim.config import RadioSection
from desim.kernel.env import Priority
from desim.net.batches import DsrcSend
from desim.net.cca import SenseListener
from desim.net.devices import ALTERNATING, CONTINUOUS
from desim.net.dsrc import DsrcPath
from desim.net.edca import EdcaMac
from desim.net.mac import ChannelMac
from desim.net.medium import Channel
from radio_models import airtime_s
from radio_models.mac80211p import DCF, EDCA, SLOT_US, VULNERABLE_US, aifs_s
from tests.unit.net.harness import Harness, channel_cfg

SLOT_S = SLOT_US / 1e6
VO_AIFS_S, BE_AIFS_S = aifs_s("AC_VO"), aifs_s("AC_BE")  # 58 us, 110 us
FRAME_S = float(airtime_s(100, 6.0))  # 184 us


def us(t_s: float) -> int:
    return round(t_s * 1e6)


def enqueue_at(h: Harness, t_s: float, sender: int, ac="AC_VO", mpdu_bytes=100) -> None:
    h.kernel.at(t_s).callbacks.append(
        lambda _e: h.macs["cch"].enqueue(h.frame(sender, ac=ac, mpdu_bytes=mpdu_bytes))
    )


def starts_of(h: Harness, device: int) -> list[float]:
    return sorted(tx.t_start_s for tx, _, _ in h.ended if tx.frame.device == device)


def test_immediate_access_on_an_idle_medium_and_a_backoff_after_a_recent_busy_period():
    h = Harness([[0, 0], [50, 0]], mac="edca")
    enqueue_at(h, 0.010, sender=0)  # idle since t = 0: sent at once
    h.transmit_at(0.020, sender=1)  # ends at 0.020184
    enqueue_at(h, 0.020184 + 20e-6, sender=0)  # idle for 20 us < AIFS: waits AIFS + backoff after idle
    h.kernel.run()
    first, second = starts_of(h, 0)
    assert first == pytest.approx(0.010, abs=1e-9)
    offset_us = us(second) - us(0.020184 + VO_AIFS_S)
    assert offset_us % SLOT_US == 0 and 0 <= offset_us <= 3 * SLOT_US


def test_a_frame_queued_10_us_before_idle_starts_aifs_plus_backoff_slots_after_idle():
    offsets = set()
    for seed in range(24):
        h = Harness([[0, 0], [50, 0]], seed=seed, mac="edca")
        h.transmit_at(0.010, sender=1)
        idle_s = 0.010 + FRAME_S
        enqueue_at(h, idle_s - 10e-6, sender=0)
        h.kernel.run()
        (start,) = starts_of(h, 0)
        offsets.add(us(start) - us(idle_s + VO_AIFS_S))
    assert offsets == {0, 13, 26, 39}  # backoff uniform in [0, CWmin = 3] slots, never under AIFS


def _freeze_case(seed: int, interrupt: bool, mac: str, aifs_s: float) -> tuple[float, float | None]:
    """Device 0 (AC_BE) counts down after a neighbour's frame; optionally a second frame from the
    neighbour starts 20 us after the first slot boundary. Returns (device 0's start, second frame's end)."""
    h = Harness([[0, 0], [50, 0]], seed=seed, mac=mac)
    h.transmit_at(0.010, sender=1)
    enqueue_at(h, 0.010 + 50e-6, sender=0, ac="AC_BE")
    idle_s = 0.010 + FRAME_S
    second_end_s = None
    if interrupt:
        t_s = idle_s + aifs_s + 20e-6
        h.transmit_at(t_s, sender=1, duration_s=300e-6)
        second_end_s = t_s + 300e-6
    h.kernel.run()
    return starts_of(h, 0)[0], second_end_s


@pytest.mark.parametrize(("mac", "aifs_s", "decrements"), [("edca", BE_AIFS_S, 3), ("dcf", 58e-6, 2)])
def test_backoff_freezes_across_a_busy_period_and_resumes_after_a_new_aifs(mac, aifs_s, decrements):
    # slot boundaries at AIFS, +13, +26 us passed before the frame at +20 us was sensed (20 + 11 > 26):
    # EDCA decrements at each of them (IEEE 802.11-2016 10.22.2.4), DCF at the ends of idle slots only
    # (+13, +26: ns-3.37 ChannelAccessManager); the rest is counted after the frame and a new AIFS
    idle_s = 0.010 + FRAME_S
    for seed in range(40):
        start, _ = _freeze_case(seed, False, mac, aifs_s)
        counter = (us(start) - us(idle_s + aifs_s)) // SLOT_US
        if counter >= 4:
            break
    else:
        pytest.fail("no seed drew a backoff of 4 slots or more")
    start, second_end_s = _freeze_case(seed, True, mac, aifs_s)
    assert us(start) == us(second_end_s + aifs_s) + (counter - decrements) * SLOT_US


def test_two_stations_enqueued_at_the_same_instant_on_an_idle_medium_collide():
    h = Harness([[0, 0], [20, 0], [10, 10]], mac="edca")
    enqueue_at(h, 0.010, sender=0)
    enqueue_at(h, 0.010, sender=1)
    h.kernel.run()
    assert starts_of(h, 0) == starts_of(h, 1) == [pytest.approx(0.010, abs=1e-9)]
    assert h.outcomes(0)["d2"] == "collision" and h.outcomes(1)["d2"] == "collision"


def test_two_stations_queued_during_a_busy_period_collide_when_their_counters_match():
    # AC_VO counters uniform in [0, 3]: the same slot with probability 1/4 (99 % binomial interval)
    h = Harness([[0, 0], [20, 0], [10, 10]], mac="edca")
    rounds = 400
    for k in range(rounds):
        t_s = 0.001 * (k + 1)
        h.transmit_at(t_s, sender=2)
        enqueue_at(h, t_s + 50e-6, sender=0)
        enqueue_at(h, t_s + 50e-6, sender=1)
    h.kernel.run()
    same = len(set(starts_of(h, 0)) & set(starts_of(h, 1)))
    low, high = binom.interval(0.99, rounds, 0.25)
    assert low <= same <= high


def test_the_energy_sum_of_two_frames_below_the_energy_detect_level_makes_the_channel_busy():
    # preamble detection out of the way (-50 dBm); each sender 90 m away: 20 - FSPL(90 m) = -66.9 dBm
    # at d0, below -65 dBm alone, -63.9 dBm together
    cch = channel_cfg(178, cca_threshold_dbm=-50.0, cca_ed_threshold_dbm=-65.0)
    h = Harness([[0, 0], [-90, 0], [90, 0]], cch=cch, mac="edca")
    h.transmit_at(0.001, sender=1, duration_s=400e-6)
    h.transmit_at(0.0011, sender=2, duration_s=100e-6)
    seen = {}
    for t_s in (0.00105, 0.00115, 0.00125):
        h.kernel.at(t_s).callbacks.append(
            lambda _e, t_s=t_s: seen.update({t_s: bool(h.cca.sense["cch"].busy[0])})
        )
    h.kernel.run()
    assert seen == {0.00105: False, 0.00115: True, 0.00125: False}


def test_an_alternating_sender_waits_for_its_interval_then_aifs_and_backoff():
    h = Harness([[0, 0], [50, 0]], access=[ALTERNATING, CONTINUOUS], mac="edca")
    enqueue_at(h, 0.0495, sender=0, mpdu_bytes=400)  # 584 us: would end after the CCH interval (50 ms)
    h.kernel.run()
    offset_us = us(starts_of(h, 0)[0]) - us(0.104 + VO_AIFS_S)  # next CCH interval after its 4 ms guard
    assert offset_us % SLOT_US == 0 and 0 <= offset_us <= 3 * SLOT_US


def _spy_starts(h: Harness) -> list[tuple]:
    """Wrap the medium's start: (t, sender, sensed busy since, sensed idle since, AC) of every frame."""
    seen, start, sense = [], h.medium.start, h.cca.sense["cch"]

    def spied(frame, duration_s):
        d = frame.device
        sense.ensure(d + 1)
        busy_since = float(sense.busy_since_s[d]) if sense.busy[d] else None
        assert not sense.sending[d]  # one frame on the air per device at a time
        seen.append((h.kernel.now, d, busy_since, float(sense.idle_since_s[d]), frame.ac))
        return start(frame, duration_s)

    h.medium.start = spied
    return seen


@pytest.mark.parametrize("access", [CONTINUOUS, ALTERNATING])
def test_no_frame_starts_before_its_sender_sensed_the_medium_idle_for_aifs(access):
    # 12 stations 60 m apart (the ends do not hear each other), Poisson arrivals of mixed categories
    n = 12
    h = Harness(np.column_stack((np.arange(n) * 60.0, np.zeros(n))), access=[access] * n, seed=5, mac="edca")
    seen = _spy_starts(h)
    rng = np.random.default_rng(7)
    acs = list(EDCA)
    for d in range(n):
        for t_s in np.cumsum(rng.exponential(0.0015, 150)):
            enqueue_at(h, float(t_s), sender=d, ac=acs[rng.integers(4)])
    h.kernel.run()
    assert len(seen) > 500
    for t_s, _d, busy_since, idle_since, ac in seen:
        if busy_since is not None:  # busy only from a frame it cannot sense yet
            assert us(t_s) - us(busy_since) < VULNERABLE_US
        assert us(t_s) - us(idle_since) >= us(aifs_s(ac))


@pytest.mark.parametrize(
    ("n", "ac", "until_s"),
    [
        (2, "AC_BE", 1.5),
        (5, "AC_BE", 1.0),
        (10, "AC_BE", 0.8),
        (20, "AC_BE", 0.8),
        (2, "AC_VO", 0.8),
        (5, "AC_VO", 0.4),
        (10, "AC_VO", 0.25),
        (20, "AC_VO", 0.2),
    ],
)
def test_saturated_broadcast_collisions_match_bianchi_without_doubling(n, ac, until_s):
    """P = 1 - (1 - tau)^(n - 1), tau = 2 / (W + 1), W = CWmin + 1 [Bianchi, REFERENCE MAC]. The
    interval: 99 % binomial over one station's transmissions (the share pooled over stations varies
    no more than one station's share, so this is conservative)."""
    w = EDCA[ac].cw_min + 1
    p = 1 - (1 - 2 / (w + 1)) ** (n - 1)
    share, per_station = saturated_collision_share(n, ac, until_s)
    low, high = binom.interval(0.99, per_station, p)
    assert per_station >= 150
    assert low / per_station <= share <= high / per_station, (share, p)


def test_the_dsrc_path_builds_the_mac_each_channel_names():
    cfg = RadioSection(cch=channel_cfg(178, mac="edca", contention="dcf"), sch=channel_cfg(172, mac="legacy"))
    h = Harness([[0, 0], [50, 0]])
    rng = h.kernel.rng
    channels = {
        "cch": Channel("cch", cfg.cch, rng.stream("c")),
        "sch": Channel("sch", cfg.sch, rng.stream("s")),
    }
    path = DsrcPath(cfg, kernel=h.kernel, devices=h.devices, channels=channels, rngs=rng, tap=h, out=h)
    assert isinstance(path.macs["cch"], EdcaMac) and isinstance(path.macs["sch"], ChannelMac)
    assert path.cca.sense["cch"].listener is path.macs["cch"] and path.macs["cch"].params == {"DCF": DCF}
    h.kernel.at(0.01).callbacks.append(lambda _e: path.put(DsrcSend(h.frame(0).message, 0)))
    h.kernel.run()  # a BSM on a medium idle since t = 0: sent at once
    assert [tx.t_start_s for tx, _, _ in h.ended] == [0.01] and h.outcomes() == {"d1": "delivered"}


def _vi_and_vo_after_a_busy_period(seed: int, with_vo: bool) -> dict[str, float]:
    """Device 0 queues an AC_VI (then an AC_VO) frame during device 1's 500 us frame; their starts."""
    h = Harness([[0, 0], [50, 0]], seed=seed, mac="edca")
    h.transmit_at(0.010, sender=1, duration_s=500e-6)
    enqueue_at(h, 0.0101, sender=0, ac="AC_VI")
    if with_vo:
        enqueue_at(h, 0.0101, sender=0, ac="AC_VO")
    h.kernel.run()
    return {tx.frame.ac: tx.t_start_s for tx, _, _ in h.ended if tx.frame.device == 0}


def test_a_device_whose_two_categories_are_due_in_the_same_slot_sends_the_higher_one():
    # after idle at 10.5 ms: AC_VO sends at AIFS 58 + c_VO slots, AC_VI at 71 + c_VI slots: the same
    # slot when c_VO = c_VI + 1. Internal collision: AC_VO sends, AC_VI draws again [802.11-2016 10.22.2.4]
    idle_s, same_slot = 0.0105, 0
    for seed in range(40):
        c_vi = (us(_vi_and_vo_after_a_busy_period(seed, False)["AC_VI"]) - us(idle_s + aifs_s("AC_VI"))) // 13
        starts = _vi_and_vo_after_a_busy_period(seed, True)  # the AC_VI counter is the same draw
        c_vo = (us(starts["AC_VO"]) - us(idle_s + VO_AIFS_S)) // 13
        assert abs(starts["AC_VI"] - starts["AC_VO"]) >= FRAME_S - 1e-9  # never two frames at once
        if c_vo == c_vi + 1:
            same_slot += 1
            assert starts["AC_VI"] >= starts["AC_VO"] + FRAME_S + aifs_s("AC_VI") - 1e-9
    assert same_slot > 0


def test_the_cca_reports_each_devices_transitions_by_preamble_detection_sending_and_energy():
    # d1 at 100 m hears d0 at -67.8 dBm (>= -85: preamble detected); d2 at 5 km hears nothing
    h = Harness([[0, 0], [100, 0], [5000, 0]], mac="edca")
    changes = []

    class Listener(SenseListener):
        def on_busy(self, devices, t_s):
            changes.append(("busy", sorted(devices.tolist()), round(t_s * 1e6)))

        def on_idle(self, devices, t_s):
            changes.append(("idle", sorted(devices.tolist()), round(t_s * 1e6)))

    h.cca.sense["cch"].listener = Listener()
    h.transmit_at(0.001, sender=0, duration_s=100e-6)
    h.transmit_at(0.00105, sender=1, duration_s=100e-6)  # d0 and d1 already busy: no change then
    h.kernel.run()
    assert changes == [("busy", [0, 1], 1000), ("idle", [0, 1], 1150)]


def test_a_frame_sent_at_once_makes_a_function_due_in_the_same_slot_draw_again():
    # two AC_VI frames: the first sent at once, the second after its post-transmission backoff; an
    # AC_VO frame arriving in that very slot (before the AC_VI decision) is sent at once, and the AC_VI
    # function draws again instead of sending a second frame at the same time
    def run(vo_at_s=None):
        h = Harness([[0, 0], [50, 0]], seed=3, mac="edca")
        enqueue_at(h, 0.010, sender=0, ac="AC_VI")
        enqueue_at(h, 0.010, sender=0, ac="AC_VI")
        if vo_at_s is not None:
            frame = h.frame(0, ac="AC_VO")
            h.kernel.at(vo_at_s, Priority.SEND).callbacks.append(lambda _e: h.macs["cch"].enqueue(frame))
        h.kernel.run()
        return {tx.frame.ac: tx.t_start_s for tx, _, _ in h.ended if tx.t_start_s > 0.010}

    vi_s = run()["AC_VI"]
    starts = run(vi_s)
    assert starts["AC_VO"] == vi_s
    assert starts["AC_VI"] >= vi_s + FRAME_S + aifs_s("AC_VI") - 1e-9


@pytest.mark.parametrize("interfered", [False, True])
def test_a_device_waits_eifs_after_a_reception_it_failed_to_decode(interfered):
    # d0 locks on d1's frame (200 m); with `interfered`, d2 (200 m on the other side, as strong) starts
    # 50 us later and d1's frame fails at d0 (SINR 0 dB); d0's frame, queued during d1's, then waits
    # EIFS - DIFS = SIFS + ACK = 120 us more than AIFS after d1's end (802.11-2016 10.3.2.3.7)
    nist = channel_cfg(reception={"type": "nist"})
    offsets = set()
    for seed in range(24):
        h = Harness([[0, 0], [200, 0], [-200, 0]], cch=nist, seed=seed, mac="edca")
        h.transmit_at(0.010, sender=1)
        if interfered:
            h.transmit_at(0.010 + 50e-6, sender=2, mpdu_bytes=10)  # 80 us: ends before d1's (184 us)
        enqueue_at(h, 0.010 + 100e-6, sender=0)
        h.kernel.run()
        first = next(i for i, (tx, _, _) in enumerate(h.ended) if tx.frame.device == 1)
        assert h.outcomes(first)["d0"] == ("collision" if interfered else "delivered")
        (start,) = starts_of(h, 0)
        offsets.add(us(start) - us(0.010 + FRAME_S + VO_AIFS_S + (120e-6 if interfered else 0.0)))
    assert offsets == {k * SLOT_US for k in range(4)}  # then the backoff, 0..3 slots of AC_VO


def test_functions_of_departed_devices_are_dropped_once_nothing_is_pending():
    """The MAC's per-device state is bounded by the devices present: a device that left is forgotten when
    a new device first contends, unless a countdown of its own is still pending."""
    h = Harness([[0, 0], [50, 0], [100, 0]], mac="edca")
    mac = h.macs["cch"]
    enqueue_at(h, 0.010, sender=0)
    enqueue_at(h, 0.010, sender=1)  # same instant: backoff, then its post-backoff pending a while
    h.kernel.run()
    assert set(mac.functions) == {0, 1}
    h.devices.remove("d0", 0.02)
    h.devices.remove("d1", 0.02)
    enqueue_at(h, 0.030, sender=2)
    h.kernel.run()
    assert set(mac.functions) == {2}, "departed devices with nothing pending are kept"
    assert len(starts_of(h, 2)) == 1
