"""The wrapper's own cost (issue 13: at most 1.10x raw vqf), as classes of work it must not do:

1. copy the input per call: channels are C-contiguous whatever the source layout (a MATLAB file loads column-major),
   and vqf gets the stream's own arrays;
2. check again what a container already guaranteed: the output stream reuses the input's validated time axis;
3. the still-phase and norm checks, rewritten for that layout, decide exactly as before.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest
import scipy.io

from inertia.core import units
from inertia.core.channels import Channel
from inertia.core.errors import InertiaWarning, ValidationError
from inertia.core.stream import SensorStream
from inertia.io.broad import BROAD_RATE_HZ, read_broad_trial
from inertia.orientation import api, estimate_orientation


# ---- 1. no copy per call -------------------------------------------------------------------------------------
@pytest.mark.parametrize("layout", ["fortran", "transposed", "strided", "int-list"])
def test_a_copied_channel_is_c_contiguous(layout):
    base = np.arange(60.0).reshape(20, 3)
    data = {"fortran": np.asfortranarray(base), "transposed": np.ascontiguousarray(base.T).T,
            "strided": np.arange(120.0).reshape(20, 6)[:, ::2], "int-list": base.astype(int).tolist()}[layout]
    ch = Channel(data, "m/s^2", kind="acc")
    assert ch.data.flags.c_contiguous and not ch.data.flags.writeable
    assert np.array_equal(ch.data, np.asarray(data, dtype=float))


def _broad_file(tmp_path, n=400, seed=0):
    rng = np.random.default_rng(seed)
    q = rng.normal(size=(n, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    d = {"imu_gyr": rng.normal(0, 0.5, (n, 3)), "imu_acc": rng.normal(0, 1, (n, 3)) + [0, 0, 9.81],
         "imu_mag": rng.normal(0, 1, (n, 3)) + [10, 20, -40], "opt_quat": q, "opt_pos": rng.normal(size=(n, 3)),
         "movement": np.ones((n, 1), np.uint8), "sampling_rate": np.array([[BROAD_RATE_HZ]])}
    p = tmp_path / f"0{seed + 1}_undisturbed_slow_rotation_A.mat"
    scipy.io.savemat(p, d)
    return p


@pytest.mark.parametrize("seed", [0, 1])
def test_the_broad_reader_hands_over_c_contiguous_channels(tmp_path, seed):
    s = read_broad_trial(_broad_file(tmp_path, seed=seed))
    layouts = {nm: s[nm].flags.c_contiguous for nm in s.channel_names}
    assert all(layouts.values()), layouts


@pytest.mark.parametrize("offline", [False, True])
@pytest.mark.parametrize("use_mag", [True, False])
def test_vqf_gets_the_streams_own_arrays(tmp_path, monkeypatch, offline, use_mag):
    import vqf

    s = read_broad_trial(_broad_file(tmp_path))
    seen: list[tuple[np.ndarray, ...]] = []

    real_batch, real_offline = vqf.VQF.updateBatch, vqf.offlineVQF

    class Spy(vqf.VQF):
        def updateBatch(self, *arrays):  # vqf's name
            seen.append(arrays)
            return real_batch(self, *arrays)

    def spy_offline(*args):
        seen.append(tuple(a for a in args[:3] if a is not None))
        return real_offline(*args)

    monkeypatch.setattr(vqf, "VQF", Spy)
    monkeypatch.setattr(vqf, "offlineVQF", spy_offline)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", InertiaWarning)
        out = estimate_orientation(s, "vqf", sensor="imu", offline=offline, use_mag=use_mag)
    assert len(seen) == 1
    names = ["imu.gyr", "imu.acc"] + (["imu.mag"] if use_mag else [])
    arrays = [a for a in seen[0] if a is not None]
    assert len(arrays) == len(names)
    for nm, a in zip(names, arrays, strict=True):
        assert np.shares_memory(a, s[nm]), f"{nm} was copied before vqf"
    assert out.n == s.n


# ---- 2. what the container guaranteed is not checked again --------------------------------------------------
def _stream(n=50, rate=100.0):
    return SensorStream.regular(rate, {"imu.acc": Channel(np.zeros((n, 3)) + [0, 0, 9.81], "m/s^2", kind="acc")},
                                t0=3.0, metadata={"a": 1})


@pytest.mark.parametrize("change", ["channels", "metadata", "intervals"])
def test_replace_keeps_the_validated_time_axis(change):
    s = _stream()
    value = {"channels": {"imu.gyr": Channel(np.zeros((50, 3)), "rad/s", kind="gyr")}, "metadata": {"b": 2},
             "intervals": ()}[change]
    new = s.replace(**{change: value})
    assert new.time is s.time and new.rate == s.rate
    assert getattr(new, change) == (value if change != "channels" else new.channels)


@pytest.mark.parametrize(("channels", "message"), [
    ({"imu.acc": Channel(np.zeros((49, 3)), "m/s^2", kind="acc")}, "has 49 samples but time has 50"),
    ({"imuacc": Channel(np.zeros((50, 3)), "m/s^2", kind="acc")}, "must be '<sensor>.<quantity>'"),
    ({"imu.acc": np.zeros((50, 3))}, "must be a Channel"),
])
def test_replace_still_checks_what_it_changes(channels, message):
    with pytest.raises(ValidationError, match=message):
        _stream().replace(channels=channels)


@pytest.mark.parametrize("changes", [{"rate": 99.0}, {"time": np.r_[0.0, 0.02, 0.01, np.arange(3, 50) / 100]}])
def test_replace_of_the_time_axis_is_checked_in_full(changes):
    with pytest.raises(ValidationError, match="not regular|strictly increasing"):
        _stream().replace(**changes)


def test_the_output_stream_shares_the_inputs_time_axis(tmp_path):
    s = read_broad_trial(_broad_file(tmp_path))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", InertiaWarning)
        out = estimate_orientation(s, "vqf", sensor="imu")
    assert out.time is s.time and out.rate == s.rate and out.intervals == s.intervals


# ---- 3. the checks decide as before ---------------------------------------------------------------------------
def _acc_still_reference(acc, rate, window_s, acc_std):
    """The two-pass np.mean/np.std version the fast one replaced."""
    n = acc.shape[0]
    w = max(5, round(min(window_s * rate, n + 1)))
    nb = n // w
    still = np.zeros(n, dtype=bool)
    if nb == 0:
        return still
    blocks = acc[: nb * w].reshape(nb, w, acc.shape[1])
    with np.errstate(invalid="ignore", over="ignore"):
        mean = np.mean(blocks, axis=1, keepdims=True)
        std = np.sqrt(np.mean((blocks - mean) ** 2, axis=1))
        quiet = np.all(std < acc_std, axis=1)
        near_g = np.abs(units.row_norms(mean[:, 0]) - units.STANDARD_GRAVITY) < 2.0
    still[: nb * w] = np.repeat(quiet & near_g, w)
    return still


def _signals():
    rng = np.random.default_rng(3)
    g = np.array([0.0, 0.0, units.STANDARD_GRAVITY])
    n = 2000
    out = {"constant": np.tile(g, (n, 1)), "quiet noise": g + rng.normal(0, 0.05, (n, 3)),
           "near the threshold": g + rng.normal(0, 0.15, (n, 3)), "moving": g + rng.normal(0, 2.0, (n, 3))}
    mixed = g + rng.normal(0, 0.02, (n, 3))
    mixed[500:900] += rng.normal(0, 3.0, (400, 3))
    mixed[1200] = np.nan
    mixed[1500, 1] = np.inf
    mixed[1700:1750] = [9.81, 0.0, 0.0]  # still, but sideways: g along x
    out["mixed, NaN and inf"] = mixed
    out["column-major"] = np.asfortranarray(mixed)
    out["huge"] = g * 1e160 + rng.normal(0, 1, (n, 3))
    return out


@pytest.mark.parametrize("name", list(_signals()))
@pytest.mark.parametrize("rate", [100.0, 285.714])
def test_the_rest_finder_decides_as_the_two_pass_std(name, rate):
    acc = _signals()[name]
    got = units._acc_still(acc, rate, 1.0, 0.15)
    assert np.array_equal(got, _acc_still_reference(acc, rate, 1.0, 0.15))
    if name == "constant":
        w = round(rate)
        assert got[: (acc.shape[0] // w) * w].all()  # exact rest is rest (no negative variance from rounding)


@pytest.mark.parametrize("name", list(_signals()))
def test_squared_row_norms_match_einsum_on_the_readers_old_layout(name):
    x = _signals()[name]
    with np.errstate(over="ignore", invalid="ignore"):
        want = np.einsum("ij,ij->i", np.asfortranarray(x), np.asfortranarray(x))
    got_c, got_f = api._sq_norms(np.ascontiguousarray(x)), api._sq_norms(np.asfortranarray(x))
    assert np.array_equal(got_c, got_f, equal_nan=True)
    assert np.array_equal(np.isfinite(got_c), np.isfinite(want))
    safe = np.isfinite(want)
    assert np.allclose(got_c[safe], want[safe], rtol=1e-15, atol=0)
    # an overflowing square is inf, beyond every limit: the norm itself would be beyond too
    huge = ~np.isfinite(got_c) & np.all(np.isfinite(x), axis=1)
    assert np.all(units.row_norms(x[huge]) > max(units.PHYSICAL_MAX.values()))
