"""Radio presets: channel settings that mirror another simulator, under what the scenario sets itself.

`radio.preset = "ns3_wave"` gives both DSRC channels the values of ns-3.37's 802.11p stack as the
reference runs configure it (../shared/reference/ns3-3.37-80211p, README "Radio"); each value names
the ns-3.37 attribute it mirrors. A key the scenario or `--set` gives wins over the preset.
"""

NS3_WAVE = {
    "noise_figure_db": 7.0,  # YansWifiPhy RxNoiseFigure 7 dB
    # WifiPhy CcaSensitivity -82 dBm per 20 MHz, -85.01 for a 10 MHz PPDU (OfdmPhy::GetCcaThreshold), held
    # against the energy sum of every signal on the air (PhyEntity::DropPreambleEvent ->
    # InterferenceHelper::GetEnergyDuration); CcaEdThreshold (-62) is only for non-Wi-Fi energy
    "cca_threshold_dbm": -85.01,
    "cca_ed_threshold_dbm": -85.01,
    "mac": "edca",  # ChannelAccessManager slotted access ...
    "contention": "dcf",  # ... of OcbWifiMac without QoS: one Txop, AIFSN 2, CWmin 15
    "reception": {
        "type": "ns3_table",  # TableBasedErrorRateModel (ns-3.37's default error rate model)
        "detect_dbm": -82.0,  # ThresholdPreambleDetectionModel MinimumRssi -82 dBm
        "detect_snr_db": 4.0,  # ThresholdPreambleDetectionModel Threshold 4 dB
        "floor_dbm": -104.0,  # WifiPhy RxSensitivity -101 dBm per 20 MHz, YansWifiChannel: -104 in 10 MHz
    },  # no FrameCaptureModel: capture_margin_db stays None
    "shadowing": {"type": "no_shadowing"},  # YansWifiChannel with a loss model and no shadowing in the chain
}
PRESETS = {"none": {}, "ns3_wave": NS3_WAVE}


def under(preset: dict, given: dict) -> dict:
    """`given` over `preset`, nested dicts merged key by key (a model spec of another type replaces)."""
    merged = dict(preset)
    for key, value in given.items():
        base = merged.get(key)
        if (
            isinstance(base, dict)
            and isinstance(value, dict)
            and value.get("type", base.get("type")) == base.get("type")
        ):
            merged[key] = under(base, value)
        else:
            merged[key] = value
    return merged
