"""Reception by a step model (radio_models.reception: `sinr`, `sensitivity`), decided at a frame's end.

The SINR at each candidate sums the power of every frame that overlaps any part of this one. Causes
before the receivers' state (desim.net.medium applies half duplex and channel interval, then below
sensitivity over them): below_sensitivity (the mean power with shadowing fails the model even without
interference), fading (the faded power fails it), collision (fails only because of interference), else
delivered.
"""

import numpy as np

from desim.net.frames import COLLISION, FADING

_FADING, _COLLISION = np.int8(FADING), np.int8(COLLISION)


def decide_by_steps(channel, tx, overlapping: list[int]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(outcome code, SINR dB, below sensitivity) per candidate of an ended frame (`overlapping`: the air's
    slots of the frames overlapping it, desim.net.air)."""
    cand, n = tx.candidates, len(tx.candidates)
    if overlapping:
        interference_mw = np.full(n, channel.noise_mw)
        power_mw = channel.air.power_mw
        for o in overlapping:  # 0 at devices added after o started: o had no power there
            interference_mw += power_mw[o, cand]
        sinr_db = tx.rx_dbm - 10.0 * np.log10(interference_mw)  # > 0: the noise is in
    else:
        sinr_db = tx.rx_dbm - channel.noise_dbm  # no other frame on the air: SINR = SNR
    least_dbm = channel.min_power_dbm
    if least_dbm is not None:  # without interference the reception model is one power threshold
        fails_mean, fails_faded = tx.mean_rx_dbm < least_dbm, tx.rx_dbm < least_dbm
        fails_sinr = None
        if overlapping:
            fails_sinr = ~channel.reception.received(tx.rx_dbm, sinr_db, channel.cfg.rate_mbps)
    else:  # one call of the model for mean power alone, faded power alone, faded with interference
        parts = (tx.mean_rx_dbm, tx.rx_dbm, tx.rx_dbm)[: 3 if overlapping else 2]
        noise_dbm = channel.noise_dbm
        ratios = (tx.mean_rx_dbm - noise_dbm, tx.rx_dbm - noise_dbm, sinr_db)[: len(parts)]
        fails = ~channel.reception.received(
            np.concatenate(parts), np.concatenate(ratios), channel.cfg.rate_mbps
        )
        fails_mean, fails_faded = fails[:n], fails[n : 2 * n]
        fails_sinr = fails[2 * n :] if overlapping else None
    # the causes from the lowest precedence up, each overriding the ones before (DELIVERED is 0)
    if fails_sinr is None:
        outcome = np.multiply(fails_faded.view(np.int8), _FADING)
    else:
        outcome = np.multiply(fails_sinr.view(np.int8), _COLLISION)
        outcome[fails_faded] = FADING
    return outcome, sinr_db, fails_mean
