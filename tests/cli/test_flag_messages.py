"""Errors a CLI user can meet name the CLI's flags, not only the library's Python arguments (issue 14, item 3):
``pick the sensor ... pass sensor=NAME``, ``url=...``, ``resample() it first`` had no CLI counterpart.

Library messages name both (``sensor=NAME, CLI --sensor NAME``); options the CLI checks itself are click usage
errors naming the flag; a command that needs a regular stream offers ``--resample HZ`` (:mod:`inertia.cli._streams`).
"""

from __future__ import annotations

import socket

import numpy as np
import pytest

from inertia import Channel, SensorStream
from inertia.body.motion import example_motion
from inertia.cli._streams import regular
from inertia.core.errors import FetchError, ValidationError
from inertia.datasets import fetch
from inertia.orientation.api import estimate_orientation

from ._helpers import flat, run_main


def _imu(names: list[str], n: int = 50, *, time: np.ndarray | None = None) -> SensorStream:
    rng = np.random.default_rng(0)
    chans = {}
    for s in names:
        chans[f"{s}.acc"] = Channel(np.tile([0.0, 0.0, 9.81], (n, 1)) + 0.01 * rng.standard_normal((n, 3)),
                                    "m/s^2", kind="acc")
        chans[f"{s}.gyr"] = Channel(0.01 * rng.standard_normal((n, 3)), "rad/s", kind="gyr")
    if time is None:
        return SensorStream.regular(50.0, chans)
    return SensorStream(time, chans)


@pytest.mark.parametrize("sensors", [["left", "right"], ["a", "b", "c"], []])
def test_pick_the_sensor_names_the_flag(sensors):
    s = _imu(sensors) if sensors else SensorStream.regular(50.0, {"x.baro": Channel(np.ones(50), "Pa",
                                                                                         kind="baro")})
    with pytest.raises(ValidationError) as ei:
        estimate_orientation(s, "vqf")
    msg = str(ei.value)
    assert "pick the sensor" in msg and "sensor=NAME, CLI --sensor NAME" in msg
    for name in sensors:
        assert name in msg


@pytest.mark.parametrize("method", ["vqf", "madgwick", "accel_inclination"])
def test_an_irregular_stream_names_resample(method):
    t = np.cumsum(np.r_[0.0, np.full(49, 0.02) + np.linspace(0, 0.004, 49)])
    with pytest.raises(ValidationError) as ei:
        estimate_orientation(_imu(["imu"], time=t), method)
    assert "stream.resample(RATE_HZ), CLI --resample HZ" in str(ei.value)


@pytest.mark.parametrize(("jitter", "hint"), [(0.004, "45.45 Hz on average) and this command needs a regular stream: "
                                                      "add --resample HZ (e.g. --resample 45)"),
                                             (0.0, None),
                                             (0.02, "33.33 Hz on average) and this command needs a regular stream: "
                                                    "add --resample HZ (e.g. --resample 33)")])
def test_regular_or_resample_for_a_command(tmp_path, jitter, hint):
    """Mean intervals 22 ms and 30 ms: the mean rate and a rate to resample to are named."""
    t = np.cumsum(np.r_[0.0, np.full(49, 0.02) + np.linspace(0, jitter, 49)])
    s = _imu(["imu"], time=t) if jitter else _imu(["imu"])
    if hint is None:
        assert regular(s, None, "rec.npz") is s
        return
    with pytest.raises(ValidationError) as ei:
        regular(s, None, tmp_path / "rec.npz")
    msg = str(ei.value)
    assert msg.startswith(f"{tmp_path / 'rec.npz'}: its time stamps are irregular (about ")
    assert hint in msg
    r = regular(s, 40.0, "rec.npz")
    assert r.rate == 40.0 and r.time[0] == s.time[0]


def test_resample_errors_name_the_flag():
    one = SensorStream(np.array([0.0]), {"x.acc": Channel(np.zeros((1, 3)), "m/s^2", kind="acc")})
    with pytest.raises(ValidationError, match=r"^rec.npz: --resample 100: resample\(\) needs at least two samples"):
        regular(one, 100.0, "rec.npz")


@pytest.mark.parametrize("value", ["0", "-5", "nan", "inf"])
def test_synth_rate_is_checked_by_the_cli(tmp_path, capsys, value):
    bvh = example_motion(n_frames=6).to_bvh(tmp_path / "w.bvh")
    code, out, err = run_main(capsys, "body", "synth", str(bvh), "--rate", value, "--out", str(tmp_path / "s.npz"))
    assert code == 2 and out == ""
    assert "Invalid value for '--rate': must be a finite number of Hz above 0" in flat(err)
    assert not (tmp_path / "s.npz").exists()


def _closed_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.mark.parametrize("name", ["dsads", "broad"])
def test_an_unreachable_source_names_url_and_base_url(tmp_path, capsys, monkeypatch, name):
    monkeypatch.delenv("INERTIA_FETCH_BASE_URL", raising=False)
    url = f"http://127.0.0.1:{_closed_port()}/x.zip"
    code, _, err = run_main(capsys, "datasets", "fetch", name, "--url", url, "--home", str(tmp_path), "--retries",
                            "0")
    assert code == 1
    msg = flat(err)
    assert f"{url} is unreachable" in msg
    assert "url=URL or base_url=MIRROR (CLI --url URL or --base-url MIRROR)" in msg
    with pytest.raises(FetchError, match="CLI --url URL"):
        fetch(name, tmp_path, url=url, retries=0)


@pytest.mark.parametrize("flag", [["--size", "10"], ["--sha256", "0" * 64]])
def test_size_and_sha256_on_a_many_archive_dataset_name_the_flags(tmp_path, capsys, flag):
    code, _, err = run_main(capsys, "datasets", "fetch", "qmt-fullbody", *flag, "--home", str(tmp_path))
    assert code == 1 and "size=/sha256= (CLI --size/--sha256) need a one-archive dataset" in flat(err)


def test_too_many_urls_name_the_flag(tmp_path, capsys):
    code, _, err = run_main(capsys, "datasets", "fetch", "dsads", "--url", "a.zip", "--url", "b.zip", "--home",
                            str(tmp_path))
    assert code == 1 and "got 2 URLs (CLI: one --url per archive, in that order)" in flat(err)
