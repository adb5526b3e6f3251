"""Quick-look figures (core.plot): rendered to PNG with Agg, checked through their axes."""

from __future__ import annotations

import numpy as np
import pytest
from matplotlib.figure import Figure

from inertia import Channel, SensorStream, ValidationError
from inertia.core import rotations
from inertia.core.plot import angle_error_deg, plot_orientation, plot_stream, unwrapped_ypr_deg
from tests.core.test_pandas import _stream


def _png(fig, tmp_path, name="f.png"):
    path = tmp_path / name
    fig.savefig(path, format="png")  # Figure() renders with Agg: no pyplot, no display
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_one_axis_per_quantity_with_units_and_one_line_per_component(tmp_path):
    s = _stream()
    fig = s.plot()
    assert isinstance(fig, Figure)
    _png(fig, tmp_path)
    labels = [ax.get_ylabel() for ax in fig.axes]
    assert labels == ["acc [g]", "gyr [deg/s]", "quat [1]", "label [1]", "mask [1]", "baro [Pa]"]
    assert [len(ax.get_lines()) for ax in fig.axes] == [3, 3, 4, 1, 1, 1]
    assert [ln.get_label() for ln in fig.axes[2].get_lines()] == [f"thigh.quat[{c}]" for c in "wxyz"]
    assert fig.axes[-1].get_xlabel() == "time [s]"


def test_nan_gaps_stay_gaps_and_are_shaded():
    s = _stream()  # thigh.acc NaN at samples 3, 4 and 17; thigh.gyr holds an inf at sample 5
    fig = s.plot(channels=["thigh.acc", "thigh.gyr"])
    acc_ax, gyr_ax = fig.axes
    assert np.isnan(acc_ax.get_lines()[0].get_ydata()[3])
    spans = [p for p in acc_ax.patches if p.get_label() != "_nolegend_"]
    assert len(acc_ax.patches) == 2 and spans[0].get_label() == "missing (NaN)"
    assert len(gyr_ax.patches) == 1  # inf is not finite either


def test_channels_patterns_and_same_unit_channels_share_an_axis():
    rng = np.random.default_rng(0)
    s = SensorStream.regular(50.0, {f"{p}.acc": Channel(rng.normal(size=(30, 3)), "m/s^2", kind="acc")
                                    for p in ("wrist", "ankle")} | {
        "ankle.gyr": Channel(rng.normal(size=(30, 3)), "rad/s", kind="gyr"),
        "ankle.temp": Channel(rng.normal(size=30), "1", frame="none"),
        "ankle.humidity": Channel(rng.normal(size=30), "1", frame="none")})
    fig = s.plot("*.acc")
    assert len(fig.axes) == 1 and len(fig.axes[0].get_lines()) == 6
    fig = s.plot()
    assert [ax.get_ylabel() for ax in fig.axes] == ["acc [m/s^2]", "gyr [rad/s]", "temp [1]", "humidity [1]"]


def test_ax_draws_into_the_callers_axes():
    s = _stream()
    fig = Figure()
    ax = fig.add_subplot()
    assert s.plot("thigh.acc", ax=ax) is fig
    assert len(ax.get_lines()) == 3 and ax.get_ylabel() == "acc [g]"
    axes = Figure().subplots(2)
    assert s.plot(["thigh.acc", "thigh.gyr"], ax=axes) is axes[0].figure
    assert [len(a.get_lines()) for a in axes] == [3, 3]


@pytest.mark.parametrize(("channels", "n_axes", "match"), [
    (None, 1, r"ax= gives 1 Axes but the channels' 6 quantities"),
    (["thigh.acc", "thigh.gyr"], 3, r"ax= gives 3 Axes but the channels' 2 quantities"),
])
def test_ax_of_the_wrong_count_is_refused(channels, n_axes, match):
    axes = Figure().subplots(n_axes)
    with pytest.raises(ValidationError, match=match):
        _stream().plot(channels, ax=axes)


def test_channels_that_match_nothing_are_refused():
    with pytest.raises(ValidationError, match="matches none of"):
        _stream().plot("*.mag")


def _turning(n=300, turns=3.0):
    t = np.arange(n) / 100.0
    yaw = np.linspace(0, turns * 2 * np.pi, n)
    ypr = np.stack([yaw, np.full(n, 0.2), np.full(n, -0.1)], axis=1)
    q = rotations.from_ypr(ypr)
    q[100:110] = np.nan
    return SensorStream(t, {"imu.quat": Channel(q, frame="world", kind="quat"),
                            "opt.quat": Channel(rotations.multiply(q, rotations.from_ypr([0.0, 0.0, np.radians(10)])),
                                                frame="world", kind="quat")}), np.degrees(ypr)


def test_yaw_pitch_roll_are_unwrapped_degrees(tmp_path):
    s, truth = _turning()
    ypr = unwrapped_ypr_deg(s["imu.quat"])
    ok = np.isfinite(ypr).all(axis=1)
    assert not ok[100:110].any() and ok.sum() == 290
    np.testing.assert_allclose(ypr[ok], truth[ok], atol=1e-9)
    assert ypr[-1, 0] == pytest.approx(1080.0)
    fig = plot_orientation(s, "imu.quat")
    _png(fig, tmp_path)
    (ax,) = fig.axes
    assert [ln.get_label() for ln in ax.get_lines()] == ["yaw_deg", "pitch_deg", "roll_deg"]
    assert ax.get_ylabel() == "angle [deg]" and ax.get_xlabel() == "time [s]"
    np.testing.assert_allclose(np.nanmax(ax.get_lines()[0].get_ydata()), 1080.0)
    assert len(ax.patches) == 1


def test_error_to_a_reference_channel_or_array(tmp_path):
    s, _ = _turning()
    err = angle_error_deg(s["imu.quat"], s["opt.quat"])
    np.testing.assert_allclose(err[np.isfinite(err)], 10.0, atol=1e-9)
    for ref in ("opt.quat", np.array(s["opt.quat"])):
        fig = plot_orientation(s, "imu.quat", reference=ref)
        _png(fig, tmp_path)
        (ax,) = fig.axes
        assert ax.get_ylabel() == "error [deg]" and len(ax.get_lines()) == 1
        np.testing.assert_allclose(np.nanmean(ax.get_lines()[0].get_ydata()), 10.0, atol=1e-9)


@pytest.mark.parametrize(("kwargs", "match"), [
    ({}, r"pick the quaternion channel \(channel=NAME\): this stream has 2 \(imu.quat, opt.quat\)"),
    ({"channel": "imu.nope"}, r"no channel 'imu.nope'"),
    ({"channel": "imu.quat", "reference": np.zeros((3, 4))}, r"reference must have the shape"),
])
def test_orientation_plot_refuses_an_unclear_channel(kwargs, match):
    s, _ = _turning()
    with pytest.raises(ValidationError, match=match):
        plot_orientation(s, **kwargs)


def test_a_non_quaternion_channel_is_refused():
    with pytest.raises(ValidationError, match=r"'thigh.acc' is of kind 'acc', not a quaternion"):
        plot_orientation(_stream(), "thigh.acc")
    assert isinstance(plot_stream(_stream(), "thigh.acc"), Figure)


def test_importing_inertia_does_not_import_matplotlib_or_pandas():
    import subprocess
    import sys

    code = "import sys, inertia; print('matplotlib' in sys.modules, 'pandas' in sys.modules, 'xarray' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.split() == ["False", "False", "False"]
