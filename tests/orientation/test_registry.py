"""Issue 13 item 2: one registry of orientation methods (Params dataclasses with our names and the package's
accepted, batch and online through one object), every vqf output returned, the benchmark's dispatch."""

from __future__ import annotations

import dataclasses
import warnings

import numpy as np
import pytest
import vqf as vqf_pkg

from inertia.core.errors import InertiaWarning, ValidationError
from inertia.core.stream import Channel, SensorStream
from inertia.orientation import REGISTRY, MadgwickParams, VQFParams, estimate_orientation, get_method, make_filter
from inertia.orientation.api import OUTPUT_CHANNELS, run_batch
from inertia.orientation.methods.vqf import VQF_PARAMS, vqf_batch

RATE = 100.0
BIAS = np.array([0.01, -0.007, 0.004])  # rad/s


def recording(n=2000, still_s=8.0, seed=0, bias=BIAS, disturb=None):
    """A sensor flat and still for ``still_s`` s, then turning about a tilted axis; gyroscope with ``bias``.
    ``disturb=(lo, hi)``: a magnet near the sensor over those samples (field tripled and turned)."""
    from inertia.core import rotations

    rng = np.random.default_rng(seed)
    t = np.arange(n) / RATE
    rate_z = np.where(t >= still_s, 0.6 * np.sin(0.5 * (t - still_s)), 0.0)
    rate_x = np.where(t >= still_s, 0.3 * np.sin(0.9 * (t - still_s)), 0.0)
    w = np.stack([rate_x, np.zeros(n), rate_z], axis=1)
    q = np.zeros((n, 4))
    q[0] = [1, 0, 0, 0]
    for k in range(1, n):
        q[k] = rotations.multiply(q[k - 1], rotations.from_rotvec(w[k - 1] / RATE))
    acc = rotations.rotate_inverse(q, [0.0, 0.0, 9.81]) + rng.normal(0, 0.02, (n, 3))
    field = np.tile([0.0, 20.0, -40.0], (n, 1))
    if disturb is not None:
        lo, hi = disturb
        field[lo:hi] = [60.0, -30.0, -120.0]
    mag = rotations.rotate_inverse(q, field) + rng.normal(0, 0.2, (n, 3))
    gyr = w + bias + rng.normal(0, 0.002, (n, 3))
    return gyr, acc, mag


def stream_of(gyr, acc, mag=None):
    ch = {"imu.gyr": Channel(gyr, "rad/s", kind="gyr"), "imu.acc": Channel(acc, "m/s^2", kind="acc")}
    if mag is not None:
        ch["imu.mag"] = Channel(mag, "uT", kind="mag")
    return SensorStream.regular(RATE, ch)


# ---- Params: our names, the package's names accepted and mapped, one table of ranges ------------------------------
@pytest.mark.parametrize("ours,pkg,value", [("tau_acc", "tauAcc", 1.5), ("rest_th_gyr_deg_s", "restThGyr", 3.0),
                                            ("mag_dist_rejection_enabled", "magDistRejectionEnabled", False),
                                            ("bias_sigma_init_deg_s", "biasSigmaInit", 0.0)])
def test_vqf_names_are_ours_and_the_packages_map_to_them(ours, pkg, value):
    a = VQFParams(**{ours: value})
    assert VQFParams.from_mapping({pkg: value}) == a == VQFParams.from_mapping({ours: value})
    assert a.changed() == {pkg: value}  # what reaches the package, under its name
    assert getattr(a, ours) == value and VQF_PARAMS[ours].alias == pkg
    with pytest.raises(ValidationError, match=f"vqf: parameter {ours} given twice"):
        VQFParams.from_mapping({ours: value, pkg: value})


@pytest.mark.parametrize("cls,kw,match", [
    (VQFParams, {"tau_acc": 0}, r"vqf: parameter tau_acc=0 is not accepted; expected a finite number > 0 \(s\)"),
    (VQFParams, {"rest_filter_tau": float("nan")}, "vqf: parameter rest_filter_tau=nan is not accepted"),
    (VQFParams, {"offline": 1}, "vqf: parameter offline=1 is not accepted; expected True or False"),
    (MadgwickParams, {"beta": -0.1}, r"madgwick: parameter beta=-0.1 is not accepted; expected a finite number >= 0"),
    (MadgwickParams, {"backend": "ahrs"}, "backend 'ahrs' implements only variant='fixed'"),
    (MadgwickParams, {"variant": "new"}, "variant='new' is not accepted; expected one of 'original_c', 'fixed'"),
])
def test_params_dataclasses_validate_on_construction(cls, kw, match):
    with pytest.raises(ValidationError, match=match):
        cls(**kw)
    with pytest.raises(ValidationError, match=match):
        cls.from_mapping(kw)


@pytest.mark.parametrize("name", list(REGISTRY))
def test_every_params_dataclass_is_its_table(name):
    m = get_method(name)
    p = m.params()
    spec = m.params_type.SPEC
    assert p.to_dict() == {k: q.default for k, q in spec.items()}
    assert [f.name for f in dataclasses.fields(p)] == list(spec)
    assert p.changed() == {}
    for k, q in spec.items():  # the docstring documents every parameter with what it accepts
        assert f"{k} : " in m.params_type.__doc__ and q.accepted() in m.params_type.__doc__
    with pytest.raises(dataclasses.FrozenInstanceError):
        p.__setattr__("x", 1)


def test_unknown_method_lists_the_registry():
    with pytest.raises(ValidationError, match="unknown orientation method 'kalman'; known: vqf, madgwick, "
                                              "accel_inclination"):
        get_method("kalman")


# ---- estimate_orientation: params= (instance or mapping, either names) and the old keywords as shorthands ---------
@pytest.mark.parametrize("method,variants", [
    ("vqf", [{"params": VQFParams(tau_acc=1.5, offline=True)}, {"params": {"tauAcc": 1.5, "offline": True}},
             {"params": {"tau_acc": 1.5}, "offline": True}]),
    ("madgwick", [{"params": MadgwickParams(beta=0.2, variant="fixed")}, {"beta": 0.2, "variant": "fixed"},
                  {"params": {"beta": 0.2}, "variant": "fixed"}]),
    ("vqf", [{"params": VQFParams(mag_dist_rejection_enabled=False)},
             {"params": {"magDistRejectionEnabled": False}, "beta": 0.1, "variant": "original_c"}]),
])
def test_params_instance_mapping_and_shorthands_are_one_thing(method, variants):
    s = stream_of(*recording(600))
    outs = [estimate_orientation(s, method, **kw) for kw in variants]
    for o in outs[1:]:
        np.testing.assert_array_equal(o["imu.quat"], outs[0]["imu.quat"])
        assert o.metadata["params"] == outs[0].metadata["params"]
    expected = variants[0]["params"].to_dict()
    assert outs[0].metadata["params"] == expected


@pytest.mark.parametrize("method", list(REGISTRY))
def test_the_clis_call_works_for_every_method(method):
    """The CLI passes every shorthand at its default whatever the method (``cli/orientation.py``)."""
    s = stream_of(*recording(300))
    out = estimate_orientation(s, method, sensor="imu", use_mag=True, offline=False, beta=0.1, variant="original_c")
    assert out.metadata["method"] == method and out["imu.quat"].shape == (300, 4)


@pytest.mark.parametrize("kw,match", [
    ({"tau_acc": 1.5}, "unknown keyword 'tau_acc'; shorthands: offline, beta, variant, backend; every other "
                       "parameter goes in params="),
    ({"params": VQFParams(offline=True), "offline": False}, None),  # a shorthand at its default is no conflict
    ({"params": VQFParams(offline=False), "offline": True}, "vqf: offline given twice"),
    ({"params": MadgwickParams()}, "vqf: got the parameters of another method \\(MadgwickParams\\)"),
    ({"params": [("tauAcc", 1.0)]}, "params must be a mapping of parameter names to values or a VQFParams"),
])
def test_params_and_shorthand_conflicts(kw, match):
    s = stream_of(*recording(200))
    if match is None:
        assert estimate_orientation(s, "vqf", **kw).metadata["params"]["offline"] is True
        return
    with pytest.raises(ValidationError, match=match):
        estimate_orientation(s, "vqf", **kw)


# ---- every vqf output, as the package gives it ------------------------------------------------------------------
@pytest.mark.parametrize("offline", [False, True])
@pytest.mark.parametrize("nine_d", [True, False])
def test_vqf_batch_returns_every_package_output_unchanged(offline, nine_d):
    g, a, m = recording(800)
    m = m if nine_d else None
    res = vqf_batch(g, a, m, RATE, offline=offline, params={"tau_acc": 2.0})
    pkg = (vqf_pkg.offlineVQF(g, a, m, 1 / RATE, {"tauAcc": 2.0}) if offline
           else vqf_pkg.VQF(1 / RATE, tauAcc=2.0).updateBatch(g, a, m))
    names = {"quat6D": "quat_6d", "bias": "gyr_bias", "biasSigma": "gyr_bias_sigma", "restDetected": "rest",
             "quat9D": "quat", "magDistDetected": "mag_disturbed", "delta": "heading_delta"}
    given = {k for k, v in names.items() if getattr(res, v) is not None}
    assert set(pkg) == (given - {"quat9D"} if m is None else given)
    for k, arr in pkg.items():
        np.testing.assert_array_equal(getattr(res, names[k]), arr)
    np.testing.assert_array_equal(res.quat, pkg["quat9D" if nine_d else "quat6D"])
    assert res.rest.dtype == bool and (res.mag_disturbed is None) == (not nine_d)


def test_vqf_channels_estimate_the_bias_detect_rest_and_disturbance():
    n, still = 3000, 8.0
    g, a, m = recording(n, still_s=still, disturb=(2000, 2400))
    out = estimate_orientation(stream_of(g, a, m), "vqf")
    names = set(out.channel_names)
    assert names == {"imu.quat", "imu.quat_6d", "imu.gyr_bias", "imu.gyr_bias_sigma", "imu.rest",
                     "imu.mag_disturbed", "imu.heading_delta"}
    bias, rest, dist = out.channel("imu.gyr_bias"), out.channel("imu.rest"), out.channel("imu.mag_disturbed")
    assert (bias.unit, bias.frame, rest.kind, rest.data.dtype, dist.kind) == ("rad/s", "sensor", "mask", bool, "mask")
    assert out.channel("imu.quat_6d").frame == "world" and out.channel("imu.heading_delta").unit == "rad"
    k_still = int(still * RATE)
    assert rest.data[300:k_still - 10].all() and not rest.data[: 100].any()  # rest after rest_min_t (1.5 s)
    assert not rest.data[k_still + 200:].any()  # turning
    err = np.abs(bias.data[k_still - 10] - BIAS).max()
    assert err < 0.002, (bias.data[k_still - 10], BIAS)  # rad/s, estimated during the still phase
    # disturbed from the start until vqf has seen the field long enough while turning (``mag_new_first_time``),
    # then only while the magnet is near (samples 2000-2399) and shortly after
    assert dist.data[:800].all() and not dist.data[1700:2000].any() and dist.data[2001:2400].all()
    assert not dist.data[2600:].any()
    assert set(out.metadata["outputs"]) == names and out.metadata["outputs"]["imu.rest"] == OUTPUT_CHANNELS["rest"][3]


@pytest.mark.parametrize("method,use_mag,expected", [
    ("vqf", False, {"imu.quat", "imu.gyr_bias", "imu.gyr_bias_sigma", "imu.rest"}),
    ("madgwick", True, {"imu.quat"}), ("madgwick", False, {"imu.quat"}), ("accel_inclination", True, {"imu.quat"}),
])
def test_outputs_per_method(method, use_mag, expected):
    out = estimate_orientation(stream_of(*recording(300)), method, use_mag=use_mag)
    assert set(out.channel_names) == expected


@pytest.mark.parametrize("gap", [(400, 420), (0, 30), (780, 800)])
def test_every_output_restarts_after_a_gap(gap):
    g, a, m = recording(800)
    g[gap[0]:gap[1]] = np.nan
    with pytest.warns(InertiaWarning, match=f"imu.gyr NaN/inf at samples {gap[0]}-{gap[1] - 1}"):
        out = estimate_orientation(stream_of(g, a, m), "vqf")
    lo, hi = gap
    assert np.isnan(out["imu.gyr_bias"][lo:hi]).all() and not out["imu.rest"][lo:hi].any()
    assert np.isnan(out["imu.quat_6d"][lo:hi]).all() and np.isnan(out["imu.heading_delta"][lo:hi]).all()
    if hi < 800:  # after the gap the filter starts afresh: the same as vqf on that run alone
        fresh = vqf_batch(g[hi:], a[hi:], m[hi:], RATE)
        np.testing.assert_array_equal(out["imu.gyr_bias"][hi:], fresh.gyr_bias)
        np.testing.assert_array_equal(out["imu.rest"][hi:], fresh.rest)
        np.testing.assert_array_equal(out["imu.quat"][hi:], fresh.quat)


# ---- online filters through the registry -------------------------------------------------------------------------
@pytest.mark.parametrize("method,params", [("vqf", VQFParams(tau_acc=1.0)), ("vqf", {"tauMag": 4.0}),
                                           ("madgwick", MadgwickParams(beta=0.3, variant="fixed")),
                                           ("madgwick", {"beta": 0.05})])
def test_online_filters_take_params_and_restore_state_exactly(method, params):
    g, a, m = recording(500)
    f = make_filter(method, RATE, params)
    assert f.params == get_method(method).params(params) and f.rate == RATE
    for k in range(250):
        f.update(g[k], a[k], m[k])
    st = f.state
    cont = np.array([f.update(g[k], a[k], m[k]) for k in range(250, 500)])
    h = get_method(method).online(RATE, params)
    h.state = st
    again = np.array([h.update(g[k], a[k], m[k]) for k in range(250, 500)])
    np.testing.assert_array_equal(cont, again)


@pytest.mark.parametrize("call,match", [
    (lambda: make_filter("accel_inclination", RATE), "no online filter 'accel_inclination'; online methods: vqf, "
                                                      "madgwick"),
    (lambda: make_filter("vqf", RATE, offline=True), "offline=True is the forward-backward batch filter"),
    (lambda: make_filter("madgwick", RATE, backend="ahrs", variant="fixed"), "the online filter is our port"),
    (lambda: make_filter("vqf", RATE, {"tau_acc": 1.0}, tau_mag=2.0), "either as params= or as keywords"),
])
def test_online_refusals(call, match):
    with pytest.raises(ValidationError, match=match):
        call()


def test_vqf_online_matches_batch_outputs():
    g, a, m = recording(400)
    f = make_filter("vqf", RATE, tau_acc=2.0)
    rest, bias = [], []
    for k in range(400):
        f.update(g[k], a[k], m[k])
        rest.append(f.rest)
        bias.append(f.gyr_bias)
    res = vqf_batch(g, a, m, RATE, params={"tau_acc": 2.0})
    np.testing.assert_array_equal(np.array(rest), res.rest)
    np.testing.assert_allclose(np.array(bias), res.gyr_bias, atol=1e-12)


# ---- the benchmark's dispatch: the registry with the same restart-after-NaN handling -----------------------------
@pytest.mark.parametrize("offline", [False, True])
def test_benchmark_vqf_goes_through_run_batch(offline):
    from inertia.evaluation.orientation import _vqf

    g, a, m = recording(600)
    np.testing.assert_array_equal(_vqf(g, a, m, RATE, offline, {"tauAcc": 2.0}),
                                  vqf_batch(g, a, m, RATE, offline=offline, params={"tau_acc": 2.0}).quat)
    g[100:110] = np.nan
    with pytest.warns(InertiaWarning, match="imu.gyr NaN/inf at samples 100-109"):
        q = _vqf(g, a, m, RATE, offline)
    assert np.isnan(q[100:110]).all() and np.isfinite(q[110:]).all()
    np.testing.assert_array_equal(q[110:], vqf_batch(g[110:], a[110:], m[110:], RATE, offline=offline).quat)


@pytest.mark.parametrize("method", list(REGISTRY))
def test_run_batch_equals_estimate_orientation(method):
    g, a, m = recording(500)
    g[200:205] = np.nan
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", InertiaWarning)
        res, gaps = run_batch(method, g, a, m, RATE)
        out = estimate_orientation(stream_of(g, a, m), method)
    np.testing.assert_array_equal(res.quat, out["imu.quat"])
    assert gaps.ranges() == {k: out.metadata[k] for k in gaps.ranges()}
