"""The demo behind ``inertia demo``: generated data through the library's stages, every output in one folder.

Each stage added by an issue appends its step here; nothing needs a dataset.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from inertia.core import rotations
from inertia.core.atomic import atomic_path, write_text
from inertia.core.stream import Channel, Interval, SensorStream


def synthetic_thigh_stream(rate: float = 100.0, duration: float = 10.0, seed: int = 0) -> SensorStream:
    """A generated thigh IMU doing leg-agility-like swings (acc m/s^2, gyr rad/s, true orientation).

    The thigh swings about its sensor y axis: pitch(t) = 0.5 sin(2π 1 Hz t) rad; gravity plus noise.
    """
    rng = np.random.default_rng(seed)
    t = np.arange(int(rate * duration)) / rate
    pitch = 0.5 * np.sin(2 * np.pi * 1.0 * t)
    q = rotations.from_ypr(np.column_stack([np.zeros_like(t), pitch, np.zeros_like(t)]))
    gyr = rotations.angular_velocity(q, t) + rng.normal(0, 0.01, (t.size, 3))
    acc = rotations.rotate_inverse(q, np.array([0.0, 0.0, 9.80665])) + rng.normal(0, 0.05, (t.size, 3))
    reps = [Interval(float(k), float(k) + 1.0, f"rep{k + 1}", track="repetition") for k in range(int(duration))]
    return SensorStream.regular(rate, {
        "thigh_left.acc": Channel(acc, "m/s^2", kind="acc"),
        "thigh_left.gyr": Channel(gyr, "rad/s", kind="gyr"),
        "thigh_left.quat_true": Channel(q, "1", frame="world", kind="quat"),
    }, intervals=reps, metadata={"source": "inertia.demo.synthetic_thigh_stream", "seed": seed})


def run_demo(out: str | Path) -> dict[str, Path]:
    """Run every demo step, writing into ``out``; return ``{what: path}``."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    outputs: dict[str, Path] = {}
    stream = synthetic_thigh_stream()
    outputs["thigh_stream"] = stream.save(out / "thigh_synthetic.npz")

    # body model: stick figures (truth red, estimate green as thesis fig. 5.9) and a short animation
    from inertia.body.motion import example_motion
    from inertia.body.plot import render_demo

    outputs.update({f"body_{k}": v for k, v in render_demo(out).items()})

    # virtual sensors: the five sensor sites of thesis fig. 5.2 on the generated walk, 100 Hz, MPU-9250 noise
    from inertia.sensors.placement import thesis_sites
    from inertia.sensors.synthesize import virtual_imu

    motion = example_motion(n_frames=90, rate=30.0)
    imu = virtual_imu(motion, thesis_sites(motion), 100.0, noise="default", seed=0)
    outputs["virtual_imu"] = imu.save(out / "virtual_imu_5_sites.npz")

    # orientation: VQF (6D) on the virtual left-ankle IMU against the mocap truth, inclination error in degrees
    from inertia.core import rotations
    from inertia.orientation import estimate_orientation

    ideal = virtual_imu(motion, thesis_sites(motion), 100.0, noise=None)
    report: dict[str, object] = {
        "what": "vqf offline 6D on the virtual left-ankle IMU (on the shank) of the generated 3 s walk "
                "(inertia.demo); inclination error against the mocap truth. The MPU-9250 defaults include "
                "its +-5 deg/s turn-on gyro bias, "
                "which a 3 s clip is too short for VQF to learn.",
    }
    for name, signals in (("ideal_signals", ideal), ("mpu9250_noise", imu)):
        est = estimate_orientation(signals.select(sensors="ankle_left"), "vqf", use_mag=False, offline=True)
        q_err = rotations.multiply(est["ankle_left.quat"], rotations.inverse(signals["ankle_left.quat"]))
        err = rotations.inclination(q_err)
        report[name] = {"median_deg": float(np.degrees(np.median(err))),
                        "p95_deg": float(np.degrees(np.percentile(err, 95)))}
    outputs["orientation_report"] = out / "orientation_vqf_virtual_ankle.json"
    write_text(outputs["orientation_report"], json.dumps(report, indent=2))

    # leg-agility flavour (thesis ch. 4.3.1): thigh inclination θ of the generated thigh swing, truth vs VQF
    outputs["thigh_theta_figure"] = _thigh_theta_figure(stream, out / "thigh_theta.png")

    # leg agility (thesis ch. 4): a simulated PD session (UPDRS 1 preset, seed 1) analysed as a clinic would, with
    # its variables, UPDRS estimate and the offline HTML report
    from inertia.legagility import analyze_session, simulate_session
    from inertia.legagility.report import write_report

    session = simulate_session("pd-updrs1", 1)
    result = analyze_session(session.left.stream(), session.right.stream())
    outputs["legagility_json"] = out / "legagility_pd_updrs1.json"
    write_text(outputs["legagility_json"], result.to_json())
    outputs["legagility_report"] = write_report(out / "legagility_pd_updrs1.html", result,
                                                getattr(result, "_kinematics", None))
    return outputs


def _thigh_theta_figure(stream: SensorStream, path: Path) -> Path:
    """θ (deg) of the generated thigh: from the true orientation (red) and from VQF 6D (green)."""
    from matplotlib.figure import Figure

    from inertia.orientation import estimate_orientation
    from inertia.orientation.segment import thigh_inclination

    femur = (1.0, 0.0, 0.0)  # the generated thigh swings its sensor x axis up and down
    est = estimate_orientation(stream, "vqf", sensor="thigh_left", use_mag=False)
    theta_true = np.degrees(thigh_inclination(stream["thigh_left.quat_true"], femur))
    theta_est = np.degrees(thigh_inclination(est["thigh_left.quat"], femur))
    fig = Figure(figsize=(7, 3))
    ax = fig.add_subplot()
    ax.plot(stream.time, theta_true, color="red", lw=2, label="truth")
    ax.plot(stream.time, theta_est, color="green", lw=1.2, label="VQF 6D")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("thigh inclination θ (deg)")
    ax.set_title(f"generated thigh swing: RMS error {np.sqrt(np.mean((theta_est - theta_true) ** 2)):.2f} deg")
    ax.legend(loc="upper right")
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=100, format="png")
    return path
