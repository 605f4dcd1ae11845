"""Superframe: UPER round trips within quantisation, conservative covariance, size growth, low resolution."""

from pathlib import Path

import asn1tools
import numpy as np
import pytest

from desim import messages
from desim.messages import (
    DecodeError,
    GeoReference,
    ObjectType,
    Superframe,
    decode_superframe,
    encode_superframe,
    low_resolution,
    superframe_uper,
    temporary_id,
)
from desim.messages.superframe import VAR_SATURATED_M2

GEO = GeoReference()


def superframe(k: int, seed: int = 0) -> Superframe:
    rng = np.random.default_rng(seed)
    a = rng.normal(0.0, 1.5, size=(k, 4, 4))
    state_cov = a @ a.transpose(0, 2, 1)  # position and velocity, correlated
    return Superframe(
        sender_id=temporary_id("av_3"),
        t_s=125.4,
        ref_x_m=812.3,
        ref_y_m=-95.7,
        ref_heading_rad=np.pi / 2,
        object_ids=np.arange(k) + 70000,
        xy_m=rng.uniform(-120.0, 120.0, size=(k, 2)) + (812.3, -95.7),
        vel_mps=rng.normal(0.0, 12.0, size=(k, 2)),
        cov_m2=state_cov[:, :2, :2],
        vel_cov_m2ps2=state_cov[:, 2:, 2:],
        pos_vel_cov_m2ps=state_cov[:, :2, 2:],
        age_s=rng.uniform(0.0, 2.0, size=k),
        obj_type=rng.integers(0, 4, size=k),
        msg_count=130,
    )


def test_round_trip_within_quantisation():
    sf = superframe(20)
    got = decode_superframe(encode_superframe(sf, GEO), GEO, now_s=126.0)
    assert got.sender_id == sf.sender_id and got.msg_count == 2  # 130 modulo 128
    assert got.t_s == pytest.approx(125.4)
    assert got.ref_x_m == pytest.approx(812.3, abs=0.006) and got.ref_y_m == pytest.approx(-95.7, abs=0.006)
    assert got.ref_heading_rad == pytest.approx(np.pi / 2)
    assert got.object_ids.tolist() == (np.arange(20) + 70000 - 65536).tolist()  # modulo 65536
    assert got.obj_type.tolist() == sf.obj_type.tolist()
    np.testing.assert_allclose(got.xy_m, sf.xy_m, atol=0.05 + 1e-9)  # 0.1 m, from the sent reference
    np.testing.assert_allclose(got.vel_mps, sf.vel_mps, atol=0.01 + 1e-9)  # 0.02 m/s
    np.testing.assert_allclose(got.cov_m2, sf.cov_m2, atol=0.011)  # 0.01 m^2
    np.testing.assert_allclose(got.age_s, sf.age_s, atol=0.0005 + 1e-9)  # 1 ms
    # velocity parts through the gain (0.001 /s) and the covariance left (0.01 m^2/s^2): within ~1 %
    for name in ("vel_cov_m2ps2", "pos_vel_cov_m2ps"):
        sent, decoded = getattr(sf, name), getattr(got, name)
        scale = np.abs(sent).max(axis=(1, 2), keepdims=True)
        assert np.all(np.abs(decoded - sent) <= 0.01 * scale + 0.02)


def test_decoded_state_covariance_is_positive_semi_definite_whatever_was_sent():
    # position-velocity covariances that are nearly singular, singular, saturated, unknown or zero
    rng = np.random.default_rng(5)
    a = rng.normal(0.0, 1.0, size=(200, 4, 2))  # rank 2: position and velocity fully correlated
    P = a @ a.transpose(0, 2, 1)
    P[0] = np.diag([1e-6, 1e-6, 4.0, 4.0])
    P[1] = 0.0
    P[2] = np.diag([2000.0, 2000.0, 900.0, 900.0])
    P[3, 2, 2] = np.nan
    k = len(P)
    sf = Superframe(
        1, 0.0, 0.0, 0.0, 0.0, range(k), np.zeros((k, 2)), np.zeros((k, 2)),
        P[:, :2, :2], P[:, 2:, 2:], P[:, :2, 2:], np.zeros(k), [1] * k,
    )  # fmt: skip
    got = decode_superframe(encode_superframe(sf, GEO), GEO)
    state = np.block(
        [[got.cov_m2, got.pos_vel_cov_m2ps], [got.pos_vel_cov_m2ps.transpose(0, 2, 1), got.vel_cov_m2ps2]]
    )
    eig = np.linalg.eigvalsh(state)
    assert np.all(eig >= -1e-9 * np.abs(eig).max(axis=1, keepdims=True))
    assert got.vel_cov_m2ps2[3, 0, 0] >= VAR_SATURATED_M2  # unknown: at least the saturated variance
    np.testing.assert_allclose(got.vel_cov_m2ps2[1], 0.0)  # all zero: exact velocity, uncorrelated
    np.testing.assert_allclose(got.pos_vel_cov_m2ps[1], 0.0)


def test_covariance_is_never_less_uncertain_and_stays_psd():
    cov = np.array(
        [
            [[0.07, 0.0], [0.0, 0.25]],  # exact multiples stay exact
            [[0.123, 0.0], [0.0, 0.001]],  # variances round up
            [[2000.0, 1999.0], [1999.0, 2000.0]],  # saturated, correlation 0.9995 kept
            [[1.0, 1.0], [1.0, 1.0]],  # singular (rho = 1)
            [[np.nan, 0.0], [0.0, 4.0]],  # unknown variance: "at least" the saturated one
            [[0.0, 0.0], [0.0, 0.0]],
        ]
    )
    k = len(cov)
    none = np.zeros((k, 2, 2))
    sf = Superframe(
        1,
        0.0,
        0.0,
        0.0,
        0.0,
        range(k),
        np.zeros((k, 2)),
        np.zeros((k, 2)),
        cov,
        none,
        none,
        np.zeros(k),
        [1] * k,
    )
    got = decode_superframe(encode_superframe(sf, GEO), GEO).cov_m2
    np.testing.assert_allclose(got[0], cov[0])
    assert got[1, 0, 0] == pytest.approx(0.13) and got[1, 1, 1] == pytest.approx(0.01)
    assert got[2, 0, 0] == got[2, 1, 1] == VAR_SATURATED_M2
    assert got[2, 0, 1] == pytest.approx(327.67)  # rho * 655.35 = 655.0 clipped to the covXY range
    assert got[3, 0, 1] == pytest.approx(1.0)
    assert got[4, 0, 0] == VAR_SATURATED_M2 and got[4, 0, 1] == 0.0
    assert np.all(np.linalg.eigvalsh(got) >= -1e-12)
    finite = np.isfinite(cov[:, 0, 0])
    assert np.all(
        np.diagonal(got[finite], axis1=1, axis2=2)
        >= np.minimum(np.diagonal(cov[finite], axis1=1, axis2=2), VAR_SATURATED_M2) - 1e-12
    )


def test_size_grows_linearly_with_objects():
    sizes = [len(encode_superframe(superframe(k), GEO)) for k in (0, 1, 10, 50)]
    assert sizes == sorted(set(sizes))  # strictly increasing
    per_object = (sizes[3] - sizes[1]) / 49
    assert per_object == pytest.approx(254 / 8, abs=0.1)  # 142 + 7 x 16 bits per DetectedObject
    assert sizes[2] - sizes[1] == pytest.approx(9 * per_object, abs=1.5)
    assert sizes[0] == 18  # 4 + 7 + 16 + 31 + 32 + 15 bits of header, 8 of count, 1 extension bit


def test_empty_superframe_round_trip():
    got = decode_superframe(encode_superframe(superframe(0), GEO), GEO)
    assert got.xy_m.shape == (0, 2) and got.cov_m2.shape == (0, 2, 2) and got.t_s == pytest.approx(5.4)


def test_low_resolution_keeps_the_nearest_objects_in_order():
    sf = superframe(5)
    sf.xy_m[:] = np.array([[50.0, 0.0], [5.0, 0.0], [0.0, -20.0], [0.0, 100.0], [1.0, 1.0]]) + (812.3, -95.7)
    low = low_resolution(sf, 3)
    assert low.object_ids.tolist() == sf.object_ids[[1, 2, 4]].tolist()
    np.testing.assert_array_equal(low.cov_m2, sf.cov_m2[[1, 2, 4]])
    assert low.sender_id == sf.sender_id and low.t_s == sf.t_s and len(sf.object_ids) == 5
    assert len(low_resolution(sf, 10).object_ids) == 5 and len(low_resolution(sf, 0).object_ids) == 0
    assert len(encode_superframe(low, GEO)) < len(encode_superframe(sf, GEO))


def test_encoder_rejects_what_it_cannot_send():
    with pytest.raises(ValueError, match="at most 255"):
        encode_superframe(superframe(256), GEO)
    sf = superframe(2)
    sf.ref_x_m = np.nan
    with pytest.raises(ValueError, match="reference position"):
        encode_superframe(sf, GEO)
    with pytest.raises(ValueError, match="differ in length"):
        none = np.zeros((2, 2, 2))
        Superframe(
            1, 0.0, 0.0, 0.0, 0.0, [1, 2], np.zeros((1, 2)), np.zeros((2, 2)), np.eye(2)[None], none, none,
            [0, 0], [0, 0],
        )  # fmt: skip


def test_object_type_matches_the_asn1_enumeration():
    asn = asn1tools.parse_files(str(Path(messages.__file__).parent / "superframe_subset.asn"))
    values = asn["DesimSuperframe"]["types"]["ObjectType"]["values"]
    assert [(t.name.lower(), t.value) for t in ObjectType] == [tuple(v) for v in values]


def test_decoder_rejects_malformed_frames():
    data = encode_superframe(superframe(3), GEO)
    with pytest.raises(DecodeError) as raised:
        decode_superframe(data[:-5], GEO)
    assert raised.value.kind == "truncated"
    # Reference latitude is 31 bits after 4 + 7 + 16 bits and the extension bit: all ones = 2^31 - 1 > range.
    bits = int.from_bytes(data, "big")
    start = len(data) * 8 - 1 - 59 - 31
    with pytest.raises(DecodeError) as raised:
        decode_superframe((bits | ((2**31 - 1) << start)).to_bytes(len(data), "big"), GEO)
    assert raised.value.kind == "out_of_range"


def test_compiled_covariance_units_are_the_array_ones():
    """Covariances of every scale, with NaN, infinite and singular ones: the compiled units (position,
    gains, velocity covariance) are those of the numpy formulation, or the compiled pass declines (a
    singular sent position covariance, then encoded by the numpy path)."""
    from desim.messages import superframe as sfm
    from desim.messages import superframe_core

    rng = np.random.default_rng(1)
    compared = declined = 0
    for trial in range(2000):
        k = int(rng.integers(0, 30))
        a = rng.normal(0, rng.choice([0.01, 0.3, 2.0, 50.0]), (k, 4, 4))
        P = a @ a.transpose(0, 2, 1)
        if k and trial % 5 == 0:
            P[rng.integers(0, k), 0, 0] = np.nan
        if k and trial % 7 == 0:
            P[rng.integers(0, k), 2:, 2:] = np.inf
        if k and trial % 11 == 0:
            P[rng.integers(0, k), :2, :2] = 0.0
        cov, vel_cov, pos_vel = P[:, :2, :2], P[:, 2:, 2:], P[:, :2, 2:]
        with np.errstate(all="ignore"):
            pos_units = sfm._covariance_units(cov)
            gain, vel = sfm._velocity_given_position_units(pos_units, vel_cov, pos_vel)
        assert np.array_equal(superframe_core.covariance_units(cov), pos_units), trial
        gain_c, vel_c, ok = superframe_core.velocity_given_position_units(pos_units, vel_cov, pos_vel)
        if ok:
            assert np.array_equal(gain_c, gain) and np.array_equal(vel_c, vel), trial
            compared += 1
        else:
            declined += 1
    assert compared > 1500 and declined > 50


def _decoded_as_arrays(table: np.ndarray, ref_x_m: float, ref_y_m: float) -> dict[str, np.ndarray]:
    """The decoded objects in numpy's operations (stacked 2x2 matmuls): the reference of the compiled
    decoding."""
    col = {name: table[:, i] for i, (name, _, _) in enumerate(superframe_uper.OBJECT_LAYOUT)}

    def symmetric(x, y, xy):
        return np.stack([x, xy, xy, y], axis=1).reshape(-1, 2, 2)

    cov = symmetric(col["varX"], col["varY"], col["covXY"]) * 0.01
    gain = (
        np.stack([col[g] for g in ("gainXX", "gainXY", "gainYX", "gainYY")], axis=1).reshape(-1, 2, 2) * 0.001
    )
    vel_pos = gain @ cov
    left = symmetric(col["velVarX"], col["velVarY"], col["velCovXY"]) * 0.01
    return {
        "xy_m": np.column_stack([ref_x_m + col["offsetX"] * 0.1, ref_y_m + col["offsetY"] * 0.1]),
        "vel_mps": np.column_stack([col["velX"], col["velY"]]) * 0.02,
        "cov_m2": cov,
        "vel_cov_m2ps2": left + vel_pos @ gain.transpose(0, 2, 1),
        "pos_vel_cov_m2ps": vel_pos.transpose(0, 2, 1),
        "age_s": col["ageMs"] * 0.001,
    }


def test_compiled_decoding_gives_the_array_values():
    """Random object tables over every element's range (covariances positive semi-definite in units): the
    compiled decoding (superframe_core.decoded) equals numpy's stacked-matmul form bit for bit, and
    refuses a covariance that is not positive semi-definite."""
    from desim.messages import superframe_core

    rng = np.random.default_rng(3)
    lo = np.array([lo for _, lo, _ in superframe_uper.OBJECT_LAYOUT])
    hi = np.array([hi for _, _, hi in superframe_uper.OBJECT_LAYOUT])
    col = {name: i for i, (name, _, _) in enumerate(superframe_uper.OBJECT_LAYOUT)}
    for trial in range(300):
        k = int(rng.integers(0, 40))
        table = rng.integers(lo, hi, (k, len(lo)), endpoint=True)
        for var_x, var_y, cov in (("varX", "varY", "covXY"), ("velVarX", "velVarY", "velCovXY")):
            bound = np.floor(np.sqrt(table[:, col[var_x]] * table[:, col[var_y]]))
            table[:, col[cov]] = np.clip(table[:, col[cov]], -bound, bound)
        ref = rng.uniform(-5000, 5000, 2)
        packed, failed = superframe_core.decoded(table, *ref)
        assert failed == 0
        expected = _decoded_as_arrays(table, *ref)
        got = {
            "xy_m": packed[:, 0:2], "vel_mps": packed[:, 2:4], "cov_m2": packed[:, 4:8].reshape(k, 2, 2),
            "vel_cov_m2ps2": packed[:, 8:12].reshape(k, 2, 2),
            "pos_vel_cov_m2ps": packed[:, 12:16].reshape(k, 2, 2), "age_s": packed[:, 16],
        }  # fmt: skip
        for name, value in expected.items():
            np.testing.assert_array_equal(got[name], value, err_msg=f"{name}, trial {trial}")
        if k:
            bad = table.copy()
            bad[0, col["covXY"]] = int(np.sqrt(bad[0, col["varX"]] * bad[0, col["varY"]])) + 1
            assert superframe_core.decoded(bad, *ref)[1] == superframe_core.POSITION_NOT_PSD
            bad = table.copy()
            bad[-1, col["velCovXY"]] = int(np.sqrt(bad[-1, col["velVarX"]] * bad[-1, col["velVarY"]])) + 1
            assert superframe_core.decoded(bad, *ref)[1] == superframe_core.VELOCITY_NOT_PSD


def test_a_decoded_superframe_packs_its_objects_as_the_fields_read():
    """decode_superframe hands over the packed objects it decoded; they are the fields' values in
    Superframe.packed's columns (what a superframe made otherwise packs on first use)."""
    got = decode_superframe(encode_superframe(superframe(9, seed=4), GEO), GEO)
    fields = Superframe(**{f: getattr(got, f) for f in got.__dataclass_fields__})  # packs on first use
    np.testing.assert_array_equal(got.packed, fields.packed)
    assert got.packed.shape == (9, 17)
