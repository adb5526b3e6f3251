"""Issue 12 items 1, 2, 10: every parameter checked before a compiled library sees it, degenerate streams refused or
reported, a deg/s gyroscope declared rad/s caught at rest."""

from __future__ import annotations

import dataclasses
import json
import subprocess
import sys
import textwrap
import warnings
from pathlib import Path

import numpy as np
import pytest

from inertia.core.errors import InertiaWarning, UnitError, ValidationError
from inertia.core.stream import Channel, SensorStream
from inertia.orientation import estimate_orientation, make_filter
from inertia.orientation.methods.madgwick import MadgwickFilter, madgwick_ahrs, madgwick_batch, madgwick_many
from inertia.orientation.methods.vqf import VQF_PARAMS, VQFFilter, vqf_batch
from inertia.orientation.registry import REGISTRY

SRC = Path(__file__).resolve().parents[2] / "src"
METHODS = ("vqf", "madgwick", "accel_inclination")


BIAS = np.array([0.004, -0.003, 0.002])  # rad/s, a MEMS gyroscope's bias of the size BROAD's has


def imu(n=400, rate=100.0, seed=0, gyr=None, still_s=0.0, spin=0.0, bias=BIAS):
    """A sensor lying flat (optionally turning slowly about z at ``spin`` rad/s after ``still_s`` seconds)."""
    rng = np.random.default_rng(seed)
    t = np.arange(n) / rate
    g = bias + rng.normal(0.0, 0.003, (n, 3)) + np.where(t >= still_s, spin, 0.0)[:, None] * [0.0, 0.0, 1.0]
    acc = np.tile([0.0, 0.0, 9.81], (n, 1)) + rng.normal(0.0, 0.03, (n, 3))
    mag = np.tile([0.0, 20.0, -40.0], (n, 1)) + rng.normal(0.0, 0.3, (n, 3))
    return g if gyr is None else np.asarray(gyr, dtype=float), acc, mag


def stream(gyr, acc, mag=None, rate=100.0, gyr_unit="rad/s"):
    ch = {"imu.gyr": Channel(gyr, gyr_unit, kind="gyr"), "imu.acc": Channel(acc, "m/s^2", kind="acc")}
    if mag is not None:
        ch["imu.mag"] = Channel(mag, "uT", kind="mag")
    return SensorStream.regular(rate, ch)


# ---- class 1: parameters reaching compiled code -------------------------------------------------------------------
_ABORT_SCRIPT = textwrap.dedent("""
    import json, sys, warnings
    import numpy as np
    from inertia.core.stream import Channel, SensorStream
    from inertia.orientation import estimate_orientation, make_filter
    from inertia.orientation.methods.vqf import VQF_PARAMS, vqf_batch
    warnings.simplefilter("ignore")
    rng = np.random.default_rng(0)
    n = 300
    g, a = rng.normal(0, 0.01, (n, 3)), np.tile([0, 0, 9.81], (n, 1)) + rng.normal(0, 0.03, (n, 3))
    m = np.tile([0.0, 20.0, -40.0], (n, 1))
    s = SensorStream.regular(100.0, {"imu.gyr": Channel(g, "rad/s", kind="gyr"),
                                     "imu.acc": Channel(a, "m/s^2", kind="acc"),
                                     "imu.mag": Channel(m, "uT", kind="mag")})
    out = {}
    for name, value, how in json.loads(sys.argv[1]):
        value = {"nan": float("nan"), "inf": float("inf"), "-inf": float("-inf")}.get(value, value)
        try:
            if how == "api":
                q = estimate_orientation(s, "vqf", params={name: value})["imu.quat"]
            elif how == "offline":
                q = estimate_orientation(s, "vqf", offline=True, params={name: value})["imu.quat"]
            elif how == "filter":
                f = make_filter("vqf", 100.0, **{name: value})
                q = np.array([f.update(g[k], a[k], m[k]) for k in range(n)])
            else:
                q = vqf_batch(g, a, m, 100.0, params={name: value}).quat
            out[f"{name}={value}/{how}"] = "finite" if np.isfinite(q).all() else "nan"
        except Exception as exc:
            out[f"{name}={value}/{how}"] = f"{type(exc).__name__}: {exc}"
    print(json.dumps(out))
""")


def _run_isolated(cases):
    """Run vqf cases in a child interpreter: a C++ assertion there ends the child (exit 134), not the test run."""
    res = subprocess.run([sys.executable, "-c", _ABORT_SCRIPT, json.dumps(cases)], capture_output=True, text=True,
                         timeout=120, env={"PYTHONPATH": str(SRC), "PATH": "/usr/bin:/bin"})
    assert res.returncode == 0, f"child exited {res.returncode}: {res.stderr[-500:]}"
    return json.loads(res.stdout.strip().splitlines()[-1])


def test_bad_vqf_parameters_are_refused_and_never_abort():
    bad = [("tauAcc", -1, "api"), ("tauAcc", 0, "api"), ("tauAcc", 0, "offline"), ("tauAcc", "nan", "filter"),
           ("restFilterTau", 0, "api"), ("restFilterTau", -2.5, "batch"), ("biasForgettingTime", 0, "api"),
           ("tauMag", "inf", "api"), ("biasSigmaRest", -1, "offline"), ("magRejectionFactor", 0, "filter"),
           ("tauAcc", "3", "api"), ("motionBiasEstEnabled", 1, "api"), ("tauAcc", None, "batch")]
    out = _run_isolated(bad)
    for (name, _value, _how), (key, msg) in zip(bad, out.items(), strict=True):
        assert msg.startswith("ValidationError: vqf: parameter "), (key, msg)
        assert f"{name}=" in msg and "expected" in msg, (key, msg)
    assert "expected a finite number > 0 (s)" in out["tauAcc=-1/api"]
    assert "True or False" in out["motionBiasEstEnabled=1/api"]


def test_vqf_parameters_at_their_limits_run():
    limits = [(p.alias, p.low if not p.low_open else 1e-3, "api") for p in VQF_PARAMS.values() if p.kind == "real"
              and p.low > -np.inf]
    limits += [("magCurrentTau", -1.0, "api"), ("tauAcc", 1e-3, "offline"), ("restFilterTau", 1e-3, "filter"),
               ("magDistRejectionEnabled", False, "api")]
    out = _run_isolated(limits)
    assert all(v in ("finite", "nan") for v in out.values()), out
    assert sum(v == "finite" for v in out.values()) == len(out), out


def test_vqf_spec_matches_the_package():
    """Every parameter vqf knows is declared with the package's default, and no declared one is unknown to it."""
    vqf = pytest.importorskip("vqf")
    from vqf.pyvqf import PyVQFParams

    compiled = vqf.VQF(0.01).params  # the C++ VQFParams as a dict: every name and default
    ours = {p.alias: p.default for p in VQF_PARAMS.values() if p.alias}
    assert ours == compiled
    assert set(PyVQFParams.__dataclass_fields__) == set(ours)
    assert set(VQF_PARAMS) - {p.name for p in VQF_PARAMS.values() if p.alias} == {"offline"}  # the one of ours


@pytest.mark.parametrize("method", METHODS)
def test_unknown_parameter_lists_the_known_ones(method):
    g, a, m = imu(100)
    with pytest.raises(ValidationError, match=f"{method}: unknown parameter 'tau_accel'; known: ") as e:
        estimate_orientation(stream(g, a, m), method, params={"tau_accel": 3.0})
    known = {"vqf": "offline, rest_bias_est_enabled", "madgwick": "backend, beta, variant",
             "accel_inclination": "none"}[method]
    assert any(k in str(e.value) for k in known.split(", "))
    if method == "vqf":
        assert "or the wrapped library's names, e.g. 'tauAcc'" in str(e.value)
        with pytest.raises(ValidationError, match="unknown parameter 'TauAcc'; known: .*tau_acc"):
            make_filter("vqf", 100.0, TauAcc=3.0)
        with pytest.raises(ValidationError, match="unknown parameter 'gain'"):
            vqf_batch(g, a, m, 100.0, params={"gain": 1.0})


@pytest.mark.parametrize("beta", [float("nan"), float("inf"), -0.1, "0.1", None, True])
def test_madgwick_beta_is_checked_everywhere(beta):
    g, a, m = imu(100)
    msg = r"madgwick: parameter beta=.* is not accepted; expected a finite number >= 0 \(rad/s\)"
    with pytest.raises(ValidationError, match=msg):
        estimate_orientation(stream(g, a, m), "madgwick", beta=beta)
    with pytest.raises(ValidationError, match=msg):
        MadgwickFilter(100.0, beta=beta)
    if not isinstance(beta, str | bool | type(None)):  # the array functions take numbers (bool is 0/1 there)
        with pytest.raises(ValidationError, match=msg):
            madgwick_batch(g, a, m, 100.0, beta)
        with pytest.raises(ValidationError, match=msg):
            madgwick_batch(g, a, m, 100.0, [0.1, beta])
        with pytest.raises(ValidationError, match=msg):
            madgwick_many([(g, a, m)], 100.0, [beta], ["fixed"])
        with pytest.raises(ValidationError, match=msg):
            madgwick_ahrs(g, a, m, 100.0, beta)


@pytest.mark.parametrize("kw,match", [
    ({"backend": "torch"}, "backend='torch' is not accepted; expected one of 'numpy', 'ahrs'"),
    ({"backend": None}, "backend=None is not accepted"),
    ({"variant": "new"}, "variant='new' is not accepted; expected one of 'original_c', 'fixed'"),
    ({"backend": "ahrs"}, "backend 'ahrs' implements only variant='fixed'"),
    ({"params": {"beta": 0.2}, "beta": 0.3}, "beta given twice"),
])
def test_madgwick_choices(kw, match):
    g, a, m = imu(100)
    with pytest.raises(ValidationError, match=match):
        estimate_orientation(stream(g, a, m), "madgwick", **kw)


def test_madgwick_parameters_through_params_equal_keywords():
    g, a, m = imu(200)
    s = stream(g, a, m)
    a1 = estimate_orientation(s, "madgwick", beta=0.2, variant="fixed")
    a2 = estimate_orientation(s, "madgwick", params={"beta": 0.2, "variant": "fixed"})
    assert np.array_equal(a1["imu.quat"], a2["imu.quat"])
    assert a2.metadata["params"] == {"beta": 0.2, "variant": "fixed", "backend": "numpy"}


@pytest.mark.parametrize("method,kw,owner", [
    ("vqf", {"beta": 0.3}, "madgwick"), ("vqf", {"variant": "fixed"}, "madgwick"),
    ("madgwick", {"offline": True}, "vqf"), ("accel_inclination", {"backend": "ahrs"}, "madgwick"),
])
def test_a_keyword_of_another_method_is_refused(method, kw, owner):
    g, a, m = imu(100)
    name, value = next(iter(kw.items()))
    with pytest.raises(ValidationError, match=f"{name}={value!r} applies to method '{owner}', not '{method}'"):
        estimate_orientation(stream(g, a, m), method, **kw)


@pytest.mark.parametrize("rate", [0.0, -100.0, float("nan"), float("inf"), "100"])
def test_filters_refuse_a_bad_rate(rate):
    g, a, m = imu(50)
    for call in (lambda: vqf_batch(g, a, m, rate), lambda: make_filter("vqf", rate),
                 lambda: make_filter("madgwick", rate), lambda: madgwick_batch(g, a, m, rate)):
        with pytest.raises(ValidationError, match="rate=.* is not accepted; expected a finite number > 0 \\(Hz\\)"):
            call()
    with pytest.raises(ValidationError, match="use_mag must be True or False"):
        VQFFilter(100.0, use_mag="yes")


# ---- class 2: degenerate streams ---------------------------------------------------------------------------------
@pytest.mark.parametrize("method", METHODS)
def test_empty_stream_is_refused_by_every_method(method):
    g, a, m = imu(0)
    with pytest.raises(ValidationError, match="the stream has no samples"):
        estimate_orientation(stream(g, a, m), method)


def test_empty_arrays_refused_by_the_batch_functions():
    g, a, m = imu(0)
    with pytest.raises(ValidationError, match="no samples"):
        vqf_batch(g, a, m, 100.0)
    with pytest.raises(ValidationError, match="no samples"):
        madgwick_batch(g, a, m, 100.0)


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("n", [1, 2])
def test_very_short_streams_give_a_finite_estimate(method, n):
    g, a, m = imu(n)
    q = estimate_orientation(stream(g, a, m), method)["imu.quat"]
    assert q.shape == (n, 4) and np.isfinite(q).all()
    assert np.allclose(np.linalg.norm(q, axis=1), 1.0)


@pytest.mark.parametrize("method", ["vqf", "madgwick"])
@pytest.mark.parametrize("which", ["mag", "gyr"])
def test_an_all_nan_channel_is_reported_not_silent(method, which):
    g, a, m = imu(120)
    (m if which == "mag" else g)[:] = np.nan
    with pytest.warns(InertiaWarning, match=f"imu.{which} NaN/inf at samples 0-119"):
        out = estimate_orientation(stream(g, a, m), method)
    assert np.isnan(out["imu.quat"]).all()
    assert out.metadata["input_nan_ranges"] == [[0, 120]] and out.metadata["output_nan_ranges"] == [[0, 120]]


@pytest.mark.parametrize("method", ["vqf", "madgwick"])
@pytest.mark.parametrize("value,where", [(1e200, [50, 51, 52]), (-3e5, [7]), (1e155, [0, 99])])
def test_impossible_gyro_samples_are_gaps_with_a_warning(method, value, where):
    g, a, m = imu(100)
    g[where] = value
    with pytest.warns(InertiaWarning, match=r"imu.gyr beyond any sensor's range \(norm > 1000 rad/s\)"):
        out = estimate_orientation(stream(g, a, m), method)
    q = out["imu.quat"]
    assert np.isnan(q[where]).all()
    rest = np.setdiff1d(np.arange(100), where)
    assert np.isfinite(q[rest]).all()
    flagged = sorted({i for lo, hi in out.metadata["input_implausible_ranges"] for i in range(lo, hi)})
    assert flagged == sorted(where) and out.metadata["input_nan_ranges"] == []


@pytest.mark.parametrize("value", [1e200, 1e160, 5e3])
@pytest.mark.parametrize("method", ["vqf", "madgwick"])
def test_a_whole_overflowing_gyro_is_a_unit_error(value, method):
    g, a, m = imu(100, gyr=np.full((100, 3), value))
    with pytest.raises(UnitError, match="imu.gyr: median norm .* rad/s is outside the plausible range"):
        estimate_orientation(stream(g, a, m), method)


@pytest.mark.parametrize("method", ["vqf", "madgwick"])
@pytest.mark.parametrize("rate", [1e-300, 1e-3, 0.05])
def test_a_rate_too_low_for_the_motion_is_refused(method, rate):
    g, a, m = imu(50, gyr=np.full((50, 3), 0.1))
    with pytest.raises(ValidationError, match=f"at {rate:g} Hz the gyroscope turns by a median .* half a turn"):
        estimate_orientation(stream(g, a, m, rate=rate), method)


@pytest.mark.parametrize("beta,rate", [(0.1, 1e-300), (200.0, 100.0)])
def test_madgwick_step_too_large_is_refused(beta, rate):
    g, a, m = imu(50, gyr=np.zeros((50, 3)))
    with pytest.raises(ValidationError, match="madgwick: beta=.* corrects by up to .* rad per sample"):
        estimate_orientation(stream(g, a, m, rate=rate), "madgwick", beta=beta)


@pytest.mark.parametrize("method", ["vqf", "madgwick"])
def test_a_very_high_rate_gives_a_finite_estimate(method):
    g, a, m = imu(50)
    q = estimate_orientation(stream(g, a, m, rate=1e300), method)["imu.quat"]
    assert np.isfinite(q).all()


@pytest.mark.parametrize("gyr", [1e200, 1e300, -1e160])
def test_madgwick_batch_never_divides_by_zero(gyr):
    """The low-level loops (one stream and a batch) survive absurd input: finite unit quaternions or NaN."""
    g, a, m = imu(20, gyr=np.full((20, 3), gyr))
    for q in (madgwick_batch(g, a, m, 100.0), madgwick_batch(g, a, m, 100.0, [0.1, 0.2]),
              madgwick_batch(g, a, m, 1e-300), MadgwickFilter(100.0).update(g[0], a[0], m[0])):
        q = np.asarray(q).reshape(-1, 4)
        ok = np.isfinite(q).all(axis=1)
        assert np.allclose(np.linalg.norm(q[ok], axis=1), 1.0)


def test_nan_the_filter_produces_is_reported(monkeypatch):
    real = REGISTRY["vqf"]

    def diverging(*args, **kw):
        res = real.run(*args, **kw)
        res.quat[30:40] = np.nan
        return res

    monkeypatch.setitem(REGISTRY, "vqf", dataclasses.replace(real, run=diverging))
    g, a, m = imu(100)
    with pytest.warns(InertiaWarning, match="vqf gave NaN from finite input at samples 30-39"):
        out = estimate_orientation(stream(g, a, m), "vqf")
    assert out.metadata["output_nan_ranges"] == [[30, 40]] and out.metadata["input_nan_ranges"] == []


# ---- class 10: a deg/s gyroscope declared rad/s ---------------------------------------------------------------------
@pytest.mark.parametrize("spin", [0.05, 0.15, 0.2])
@pytest.mark.parametrize("method", ["vqf", "madgwick"])
def test_slow_motion_in_deg_s_declared_rad_s_warns(spin, method):
    """Slow motion (median |w| well under 15 rad/s even x57) passes the median check; the rest phase catches it."""
    g, a, m = imu(1000, still_s=4.0, spin=spin)
    with pytest.warns(InertiaWarning, match=r"imu.gyr: at rest \(10.0 s\) it reads 0.2.* rad/s as declared .* looks "
                                            "like deg/s"):
        estimate_orientation(stream(np.rad2deg(g), a, m), method)
    with warnings.catch_warnings():
        warnings.simplefilter("error", InertiaWarning)
        estimate_orientation(stream(g, a, m), method)
        estimate_orientation(stream(np.rad2deg(g), a, m, gyr_unit="deg/s"), method)


@pytest.mark.realdata
def test_broad_rest_reads_rad_s_and_its_deg_s_copy_is_caught():
    """On all BROAD trials: rest (annotated or found from the accelerometer) reads well under STILL_GYRO_MAX; the same
    gyroscope in deg/s declared rad/s is caught in every trial, also where the median check passes it."""
    from inertia.core.units import STILL_GYRO_MAX, check_gyro_still, check_plausible
    from inertia.io.broad import read_broad_trial
    from tests.conftest import dataset_dir

    files = sorted((dataset_dir("broad") / "data_mat").glob("*.mat"))
    assert len(files) >= 17
    missed_by_median = 0
    for f in files:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", InertiaWarning)
            s = read_broad_trial(f)
        g, a, rest = s["imu.gyr"], s["imu.acc"], ~s["trial.movement"].astype(bool)
        for kw in ({"acc": a}, {"still": rest}, {"still": rest, "acc": a}):
            r = check_gyro_still(g, rate=s.rate, warn=False, **kw)
            assert r is not None and r.level < STILL_GYRO_MAX / 2, (f.name, kw.keys(), r)
            d = check_gyro_still(np.rad2deg(g), rate=s.rate, warn=False, **kw)
            assert d.looks_like_deg_s, (f.name, kw.keys(), d)
        try:
            check_plausible(np.rad2deg(g), "rad/s")
            missed_by_median += 1
        except UnitError:
            pass
    assert missed_by_median >= 2  # trials 04 and 14 (mostly rest): the gap this check closes
