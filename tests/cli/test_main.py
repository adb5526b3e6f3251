import json
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

import inertia
from inertia import Channel, SensorStream
from inertia.cli.main import app
from inertia.io.open import describe_file, open_recording

runner = CliRunner()


def test_version():
    r = runner.invoke(app, ["--version"])
    assert r.exit_code == 0 and inertia.__version__ in r.stdout


def test_demo_writes_outputs(tmp_path):
    out = tmp_path / "d"
    r = runner.invoke(app, ["demo", "--out", str(out)])
    assert r.exit_code == 0, r.stdout
    outputs = json.loads((out / "demo.json").read_text())
    expected = {"thigh_stream", "body_pose", "body_compare", "body_animation", "virtual_imu", "orientation_report",
                "thigh_theta_figure", "legagility_json", "legagility_report"}
    assert expected <= set(outputs)
    for name, p in outputs.items():
        path = out.joinpath(p)
        assert path.parent == out and path.is_file() and path.stat().st_size > 0, name
        assert f"{name}: {p}" in r.stdout
    report = json.loads(Path(outputs["orientation_report"]).read_text())
    assert {"what", "ideal_signals", "mpu9250_noise"} <= set(report)
    assert 0.0 <= report["ideal_signals"]["median_deg"] <= report["ideal_signals"]["p95_deg"] < 90.0
    assert SensorStream.load(outputs["thigh_stream"]).n == 1000
    for figure in ("body_pose", "body_compare", "thigh_theta_figure"):
        assert Path(outputs[figure]).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", figure
    session = json.loads(Path(outputs["legagility_json"]).read_text())
    assert len(session["left"]["repetitions"]) == len(session["right"]["repetitions"]) == 10
    assert session["right"]["updrs"]["score"] in range(5) and "right_left_difference_pct" in session
    html = Path(outputs["legagility_report"]).read_text()
    # self-contained and offline: figures inline, no URL (":" is not in base64's alphabet)
    assert html.startswith("<!DOCTYPE html>") and "data:image/png;base64," in html and "://" not in html
    assert not [p.name for p in out.iterdir() if p.name.endswith((".tmp", ".part"))]


def test_info_on_a_stream_file(tmp_path):
    s = SensorStream.regular(50.0, {"wrist.acc": Channel(np.zeros((10, 3)), "m/s^2", kind="acc")})
    p = s.save(tmp_path / "s.npz")
    r = runner.invoke(app, ["info", str(p), "--json"])
    assert r.exit_code == 0, r.stdout
    info = json.loads(r.stdout)
    assert info["streams"]["stream"]["channels"]["wrist.acc"]["unit"] == "m/s^2"
    assert open_recording(p)["stream"].equals(s)


def test_info_on_an_unknown_file_names_it(tmp_path):
    p = tmp_path / "mystery.bin"
    p.write_bytes(b"\x00\x01")
    with pytest.raises(inertia.FileFormatError, match="mystery.bin"):
        describe_file(p)


def test_info_on_a_dsads_segment(tmp_path):
    d = tmp_path / "a01" / "p1"
    d.mkdir(parents=True)
    rows = "\n".join(",".join(["9.8"] * 45) for _ in range(125))
    (d / "s01.txt").write_text(rows + "\n")
    info = describe_file(d / "s01.txt")
    assert info["format"] == "dsads" and info["streams"]["stream"]["samples"] == 125
