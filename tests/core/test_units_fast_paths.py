"""The fast paths that keep ``estimate_orientation``'s own cost under 10 % of vqf's (issue 13 item 2) give the same
answers as the plain computations: plausibility with precomputed norms and without sorting, the across-gravity rate
on the rest rows only, and the quick still-phase check."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from inertia.core import units
from inertia.core.errors import InertiaWarning, UnitError


def _outcome(fn):
    try:
        fn()
    except UnitError as exc:
        return str(exc)
    return None


@pytest.mark.parametrize("unit,values", [
    ("rad/s", np.array([[15.0, 0, 0]] * 5 + [[16.0, 0, 0]] * 5)),  # even n, median 15.5: just out
    ("rad/s", np.array([[15.0, 0, 0]] * 6 + [[16.0, 0, 0]] * 5)),  # odd n, median exactly at the limit: in
    ("rad/s", np.array([[14.0, 0, 0]] * 5 + [[16.0, 0, 0]] * 5)),  # even n, median 15.0: in
    ("m/s^2", np.array([[0.0, 0, 1.0]] * 7 + [[0, 0, 9.8]] * 6)),  # accelerometer in g: out
    ("m/s^2", np.array([[0.0, 0, 2.0]] * 2 + [[np.nan, 0, 0]] * 5 + [[0, 0, 9.8]] * 2)),  # NaN left out: at 2 + in
    ("uT", np.array([[0.5, 0, 0]] * 3 + [[50.0, 0, 0]] * 2)),
])
def test_check_plausible_with_norms_is_the_plain_check(unit, values):
    plain = _outcome(lambda: units.check_plausible(values, unit, name="x"))
    norms = units.row_norms(values)
    assert _outcome(lambda: units.check_plausible(values, unit, name="x", norms=norms)) == plain
    sq = np.einsum("ij,ij->i", values, values)
    assert _outcome(lambda: units.check_plausible(values, unit, name="x", sq_norms=sq)) == plain
    med = float(np.median(norms[np.isfinite(norms)]))
    lo, hi = units._PLAUSIBLE_MEDIAN_NORM[unit]
    assert (plain is None) == (lo <= med <= hi)
    if plain is not None:
        assert f"median norm {med:.4g}" in plain


@pytest.mark.parametrize("n,window_s,nan_rows", [(1, 1.0, []), (40, 0.1, [3]), (700, 1.0, [0, 350, 699]),
                                                 (700, 3.0, []), (2000, 0.5, list(range(900, 950)))])
def test_across_gravity_on_rest_rows_equals_the_full_computation(n, window_s, nan_rows):
    rng = np.random.default_rng(n)
    g = rng.normal(0, 0.1, (n, 3))
    a = rng.normal(0, 0.3, (n, 3)) + [0.0, 3.0, 9.0]
    a[nan_rows] = np.nan
    rows = rng.random(n) < 0.4
    full = units._across_gravity(g, a, window_s, 100.0)
    part = units._across_gravity(g, a, window_s, 100.0, rows=rows)
    assert np.isnan(part[~rows]).all()
    np.testing.assert_allclose(part[rows], full[rows], rtol=1e-12, atol=1e-15)
    # the reference: the window mean of acc (NaN as 0) around each row, as the check defines it
    w = max(1, round(min(window_s * 100.0, n)))
    a0 = np.where(np.isfinite(a), a, 0.0)
    for i in np.flatnonzero(rows)[:20]:
        lo, hi = max(0, i - w // 2), min(n, i - w // 2 + w)
        up = a0[lo:hi].mean(axis=0)
        up /= np.linalg.norm(up)
        np.testing.assert_allclose(part[i], g[i] - (g[i] @ up) * up, rtol=1e-9, atol=1e-15)


def _still_then_turn(n=1500, rate=100.0, bias=(0.004, -0.003, 0.002), scale=1.0, turn=0.0, seed=0):
    """Flat and still; from 6 s on a turn in place at ``turn`` rad/s (about the vertical: the accelerometer stays)."""
    rng = np.random.default_rng(seed)
    t = np.arange(n) / rate
    g = (np.array(bias) + rng.normal(0, 0.003, (n, 3)) + np.where(t > 6, turn, 0.0)[:, None] * [0, 0, 1.0]) * scale
    a = np.tile([0.0, 0.0, 9.81], (n, 1)) + rng.normal(0, 0.03, (n, 3))
    return g, a


@pytest.mark.parametrize("scale,bias,turn", [
    (1.0, (0.004, -0.003, 0.002), 0.0), (1.0, (0.004, -0.003, 0.002), 0.3), (1.0, (0.03, 0.02, 0.0), 0.5),
    (np.rad2deg(1.0), (0.004, -0.003, 0.002), 0.0), (np.rad2deg(1.0), (0.004, -0.003, 0.002), 0.3),
    (np.rad2deg(1.0), (0.0005, 0.0, 0.0), 0.0),
])
def test_quick_still_check_decides_like_the_full_one(scale, bias, turn):
    g, a = _still_then_turn(scale=scale, bias=bias, turn=turn)
    full = units.check_gyro_still(g, rate=100.0, acc=a, warn=False)
    with warnings.catch_warnings(record=True) as rec:
        warnings.simplefilter("always", InertiaWarning)
        quick = units.check_gyro_still(g, rate=100.0, acc=a, quick=True)
    assert full is not None
    if full.looks_like_deg_s:
        assert quick == full and [str(w.message) for w in rec] == [full.message]
    else:
        assert not rec and (quick is None or quick == full)
    if scale == 1.0 and turn == 0.0:
        assert quick is None  # a still rad/s gyroscope: decided without the across-gravity computation
    if turn > 0.0:
        assert quick == full  # the turn in place keeps |w| high: the bound cannot decide, the full check does


@pytest.mark.parametrize("seed", range(6))
@pytest.mark.parametrize("rate", [50.0, 285.714])
def test_the_block_bound_is_an_upper_bound_of_the_windowed_rest_rate(seed, rate):
    rng = np.random.default_rng(seed)
    n = 4000
    g = np.abs(rng.normal(0, 0.02, (n, 3))) * rng.choice([1.0, 10.0], (n, 1), p=[0.9, 0.1])
    a = np.tile([0.0, 0.0, units.STANDARD_GRAVITY], (n, 1)) + rng.normal(0, rng.choice([0.01, 0.5]), (n, 3))
    blocks, w = units._acc_still_blocks(a, rate, 1.0, 0.15)
    blocks = blocks | (rng.random(blocks.size) < 0.3)  # any pattern of rest blocks
    mask = units._block_mask(blocks, w, n)
    norms = np.sqrt(np.einsum("ij,ij->i", g, g))
    exact = units._rest_rate_bound(g, mask, w, norms)
    bound = units._block_rate_bound(norms, blocks, w)
    assert exact <= bound * (1 + 1e-12)
    assert bound <= 2 * exact * (1 + 1e-12) or exact == 0.0  # at most two blocks' worth


def test_the_block_bound_of_a_non_finite_rest_block_is_no_bound():
    norms = np.full(1000, 0.01)
    norms[150] = np.nan
    blocks = np.ones(10, dtype=bool)
    assert not units._block_rate_bound(norms, blocks, 100) <= units.STILL_GYRO_MAX


@pytest.mark.parametrize("scale", [1.0, 60.0])  # rad/s, and deg/s declared as rad/s
def test_the_quick_still_check_decides_as_the_full_one(scale):
    rng = np.random.default_rng(3)
    n = 3000
    g = rng.normal(0.004, 0.003, (n, 3)) * scale
    a = np.tile([0.0, 0.0, units.STANDARD_GRAVITY], (n, 1)) + rng.normal(0, 0.02, (n, 3))
    full = units.check_gyro_still(g, "rad/s", rate=100.0, acc=a, warn=False)
    quick = units.check_gyro_still(g, "rad/s", rate=100.0, acc=a, warn=False, quick=True)
    assert full is not None and full.looks_like_deg_s == (scale > 1)
    assert (quick is None) == (not full.looks_like_deg_s)
    if quick is not None:
        assert quick == full
