"""Realistic sensor features for the reconstruction (issue 21, item 1): the RO, RR and RH of eqs. 5.16-5.20
measured by simulated sensors instead of taken from the mocap.

From a motion (:class:`inertia.body.Motion`, body-model names, the five sites of :func:`inertia.sensors.thesis_sites`):

- **RO** (eq. 5.16): virtual IMUs (:func:`inertia.sensors.virtual_imu`: accelerometer, gyroscope, magnetometer with
  a noise preset, sampled at ``imu_upsample`` times the mocap rate) fused by VQF
  (:func:`inertia.orientation.estimate_orientation`, 9D or 6D, offline by default: a recording is reconstructed
  after the fact, and online VQF's 9D heading has not converged within Bandai's 3-10 s clips). The mounting is
  identity (sensor axes = segment axes, as ``thesis_sites``), so the estimate is the segment orientation.
  **Heading alignment**, explicit: the estimates live in VQF's world (9D: east-north-up of the simulated Earth
  field; 6D: the heading each filter started with), the mocap in its own. 9D: one constant heading offset, the
  circular mean over the first ``align_window_s`` s of the pelvis estimate against the mocap's pelvis
  (:func:`inertia.orientation.alignment.align_heading_once`), applied to all five sensors (one world for all).
  6D: each sensor aligned on its own in the same way (each 6D filter has its own heading). Nothing else is fitted:
  later heading drift stays in the features.
- **RR** (eqs. 5.17-5.18): the true distances between the sensor sites with white noise, a constant bias and a
  non-line-of-sight bias where the body blocks the path (:mod:`inertia.sensors.blocking`: capsules on the
  mocap's segments, tested every frame; a path ignores the capsules of its two sensors' segments and of the
  segments next to them: the pelvis sensor ignores the trunk and both thighs, a wrist its forearm and upper arm,
  an ankle its shank and thigh, because the sites are joint centres inside the body).
- **RH** (eqs. 5.19-5.20): ISA pressures at the true sensor heights (``altitude_m`` for the world's z = 0) with a
  turn-on offset, a random-walk drift and noise (:class:`inertia.sensors.baro_drift.BaroModel`), turned back into
  heights by :func:`inertia.sensors.isa_altitude`; each sensor's offset is removed by a calibration over the first
  ``align_window_s`` s against the true heights there (a user's standing calibration); drift and noise remain.

Randomness: one ``seed`` gives the whole output; the IMUs, the ranges and the barometers each draw from their own
child of ``numpy.random.SeedSequence(seed)``. Zero noise (:meth:`RealisticModel.ideal`) gives the ideal features
back up to the orientation filter's own error (tested).
"""

from __future__ import annotations

import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from dataclasses import replace as dc_replace
from typing import Any

import numpy as np
from numpy.typing import NDArray

from inertia.core import rotations as rot
from inertia.core.errors import InertiaWarning, ValidationError
from inertia.core.results import ResultMixin
from inertia.orientation import estimate_orientation
from inertia.orientation.alignment import align_heading_once
from inertia.reconstruct.features import SENSORS, Features, check_sensors, ideal_features, sensor_pairs
from inertia.sensors import UwbModel, isa_altitude, isa_pressure, preset, sensor_pose, thesis_sites, virtual_imu
from inertia.sensors.baro_drift import BaroModel
from inertia.sensors.blocking import BODY_CAPSULES, blocked_path, body_blocked_ranges, capsule_points
from inertia.sensors.noise import ImuNoise

__all__ = ["RealisticFeatures", "RealisticModel", "calibrated", "feature_errors", "feature_table", "mix_features",
           "synthesize_features", "table_source"]

_DEG = np.pi / 180.0
_ADJACENT = {"pelvis": ("pelvis", "chest", "thigh_left", "thigh_right"),
             **{f"forearm_{s}": (f"forearm_{s}", f"upper_arm_{s}") for s in ("left", "right")},
             **{f"shank_{s}": (f"shank_{s}", f"thigh_{s}") for s in ("left", "right")}}
"""Capsules a sensor's own paths ignore: its segment's and the adjacent ones (the sites of
:func:`inertia.sensors.thesis_sites` are joint centres, inside the body, so every path leaves through them)."""


def calibrated(noise: ImuNoise, *, gyr_bias_deg_s: float = 0.2) -> ImuNoise:
    """``noise`` after a user's calibration: the gyroscope's turn-on bias replaced by a residual of
    ``gyr_bias_deg_s`` (°/s, std; rest calibration before the recording), the accelerometer's turn-on bias, scale and
    cross-axis errors and the gyroscope's scale and cross-axis errors cut to a tenth (a factory or six-position
    calibration). White noise, bias instability, quantisation and saturation stay."""
    g, a = noise.gyr, noise.acc
    return noise.with_(part=f"{noise.part} (calibrated)",
                       gyr=replace(g, bias_std=gyr_bias_deg_s * _DEG, scale_factor_std=g.scale_factor_std / 10,
                                   misalignment_std=g.misalignment_std / 10),
                       acc=replace(a, bias_std=a.bias_std / 10, scale_factor_std=a.scale_factor_std / 10,
                                   misalignment_std=a.misalignment_std / 10))


@dataclass(frozen=True)
class RealisticModel(ResultMixin):
    """How the features are measured (see the module docstring).

    Attributes
    ----------
    noise : IMU error preset (:data:`inertia.sensors.PRESETS`, e.g. ``"bmi160"``) or ``"ideal"``.
    calibrate_imu : apply :func:`calibrated` to the preset (the user calibrates turn-on biases).
    orientation : ``"9d"`` (accelerometer, gyroscope, magnetometer) or ``"6d"`` (no magnetometer).
    offline : VQF offline (forward-backward) instead of online.
    imu_upsample : IMU rate as a multiple of the mocap rate (features are taken at the mocap frames).
    uwb : range error model (m); its ``nlos_bias_mean`` applies where the body blocks the path.
    nlos : model body blocking at all (False: line of sight everywhere).
    baro : barometer error model (Pa).
    warmup_s : s, a still stance in the first frame's pose prepended to the motion (the user stands still before
        the take: the filters converge, the headings are aligned and the barometers calibrated on it; Bandai's
        clips are 0.8-60 s long, too short for a filter started on the motion itself). Its frames are dropped
        from the output.
    align_window_s : s, the heading alignment and barometer calibration window when ``warmup_s`` is 0 (the
        first seconds of the motion itself).
    altitude_m : altitude (m) of the world's z = 0 for the ISA pressures.
    """

    noise: str = "bmi160"
    calibrate_imu: bool = True
    orientation: str = "9d"
    offline: bool = True
    imu_upsample: int = 4
    uwb: UwbModel = field(default_factory=lambda: UwbModel(noise_std=0.05, nlos_bias_mean=0.2))
    nlos: bool = True
    baro: BaroModel = field(default_factory=BaroModel)
    warmup_s: float = 3.0
    align_window_s: float = 1.0
    altitude_m: float = 0.0

    def __post_init__(self) -> None:
        preset(self.noise)
        if self.orientation not in ("9d", "6d"):
            raise ValidationError(f"orientation must be '9d' or '6d', got {self.orientation!r}")
        if isinstance(self.imu_upsample, bool) or not isinstance(self.imu_upsample, int) or self.imu_upsample < 1:
            raise ValidationError(f"imu_upsample must be a positive integer, got {self.imu_upsample!r}")
        if not (np.isfinite(self.align_window_s) and self.align_window_s > 0):
            raise ValidationError(f"align_window_s must be > 0 s, got {self.align_window_s}")
        if not (np.isfinite(self.warmup_s) and self.warmup_s >= 0):
            raise ValidationError(f"warmup_s must be >= 0 s, got {self.warmup_s}")

    @classmethod
    def ideal(cls, **changes: Any) -> RealisticModel:
        """No sensor errors anywhere (the orientation filter still runs)."""
        return cls(**{"noise": "ideal", "calibrate_imu": False, "uwb": UwbModel(noise_std=0.0, nlos_bias_mean=0.0),
                      "nlos": False, "baro": BaroModel(0.0, 0.0, 0.0), **changes})

    def imu_noise(self) -> ImuNoise:
        base = preset(self.noise)
        return calibrated(base) if self.calibrate_imu and base != preset("ideal") else base

    def to_dict(self) -> dict[str, Any]:
        return {"noise": self.noise, "calibrate_imu": self.calibrate_imu, "orientation": self.orientation,
                "offline": self.offline, "imu_upsample": self.imu_upsample, "uwb": self.uwb.to_dict(),
                "nlos": self.nlos, "baro": self.baro.to_dict(), "warmup_s": self.warmup_s,
                "align_window_s": self.align_window_s,
                "altitude_m": self.altitude_m}

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> RealisticModel:
        return cls(**{**d, "uwb": UwbModel(**d["uwb"]), "baro": BaroModel(**d["baro"])})


@dataclass(frozen=True, eq=False)
class RealisticFeatures(ResultMixin):
    """Measured features of one motion and what the synthesis found.

    Attributes
    ----------
    features : the realistic :class:`Features` (one row per mocap frame).
    ideal : the ideal features of the same frames (:func:`ideal_features`).
    nlos_fraction : per sensor pair (:func:`sensor_pairs` order), the share of frames with the path blocked.
    heading_offset_deg : per sensor, the heading offset removed (deg; 9D: the pelvis's, the same for all).
    """

    features: Features
    ideal: Features
    nlos_fraction: dict[str, float]
    heading_offset_deg: dict[str, float]

    def to_dict(self) -> dict[str, Any]:
        return {"features": self.features.to_dict(), "ideal": self.ideal.to_dict(),
                "nlos_fraction": dict(self.nlos_fraction), "heading_offset_deg": dict(self.heading_offset_deg)}

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> RealisticFeatures:
        return cls(Features.from_dict(d["features"]), Features.from_dict(d["ideal"]), dict(d["nlos_fraction"]),
                   dict(d["heading_offset_deg"]))


def _orientations(motion: Any, model: RealisticModel, seed: np.random.SeedSequence, ideal: Features,
                  frames_time: NDArray[np.float64], window_s: float) -> tuple[NDArray[np.float64], dict[str, float]]:
    """VQF orientations ``(n, B, 4)`` at the mocap frames, heading-aligned (module docstring)."""
    up = model.imu_upsample
    rate = float(motion.rate) * up
    channels = ("acc", "gyr", "mag") if model.orientation == "9d" else ("acc", "gyr")
    stream = virtual_imu(motion, thesis_sites(motion), rate, model.imu_noise(), seed=seed, channels=channels)
    n = ideal.n_frames
    take = np.arange(n) * up
    if take[-1] >= len(stream.time):
        raise ValidationError(f"the motion has {n} frames but the IMUs only {len(stream.time)} samples at {rate} Hz")
    est = []
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", InertiaWarning)
        for s in ideal.sensors:
            out = estimate_orientation(stream, "vqf", sensor=s, use_mag=model.orientation == "9d",
                                       offline=model.offline)
            est.append(np.asarray(out[f"{s}.quat"], dtype=np.float64)[take])
    q = np.stack(est, axis=1)
    offsets: dict[str, float] = {}
    if model.orientation == "9d":
        al = align_heading_once(q[:, 0], ideal.orientations[:, 0], frames_time, window_s=window_s)
        zq = rot.from_axis_angle([0.0, 0.0, 1.0], -np.deg2rad(al.offset_deg))
        q = rot.multiply(zq, q)
        offsets = {s: al.offset_deg for s in ideal.sensors}
    else:
        for b, s in enumerate(ideal.sensors):
            al = align_heading_once(q[:, b], ideal.orientations[:, b], frames_time, window_s=window_s)
            q[:, b] = al.quat
            offsets[s] = al.offset_deg
    return rot.normalize(q), offsets


def _sensor_positions(motion: Any, sensors: Sequence[str]) -> NDArray[np.float64]:
    by = {p.name: p for p in thesis_sites(motion)}
    out = []
    for s in sensors:
        i = motion.segment_index(by[s].segment)
        out.append(sensor_pose(motion.positions[:, i], motion.orientations[:, i], by[s].offset)[0])
    return np.stack(out, axis=1)


def _ranges(motion: Any, model: RealisticModel, seed: np.random.SeedSequence, sensors: Sequence[str],
            pos: NDArray[np.float64], n_w: int = 0) -> tuple[NDArray[np.float64], dict[str, float]]:
    """Measured ranges ``(n, C(B, 2))`` m and the blocked share per pair."""
    by = {p.name: p for p in thesis_sites(motion)}
    a0, a1 = capsule_points(motion, BODY_CAPSULES)
    radii = np.array([c.radius_m for c in BODY_CAPSULES])
    kids = seed.spawn(len(sensor_pairs(sensors)))
    out, frac = [], {}
    for (a, b), kid in zip(sensor_pairs(sensors), kids, strict=True):
        i, j = sensors.index(a), sensors.index(b)
        d = np.linalg.norm(pos[:, i] - pos[:, j], axis=1)
        if model.nlos:
            own = {*_ADJACENT.get(by[a].segment, (by[a].segment,)), *_ADJACENT.get(by[b].segment, (by[b].segment,))}
            keep = [c for c, cap in enumerate(BODY_CAPSULES) if cap.segment not in own]
            blk = blocked_path(pos[:, i], pos[:, j], a0[:, keep], a1[:, keep], radii[keep])
        else:
            blk = np.zeros(d.shape, dtype=bool)
        out.append(body_blocked_ranges(d, blk, model.uwb, np.random.default_rng(kid)))
        frac[f"{a}-{b}"] = float(blk[n_w:].mean())
    return np.stack(out, axis=1), frac


def _heights(model: RealisticModel, seed: np.random.SeedSequence, pos: NDArray[np.float64], rate: float,
             frames_time: NDArray[np.float64], window_s: float) -> NDArray[np.float64]:
    """Barometric heights ``(n, B - 1)`` m above the reference sensor, offsets calibrated at the start."""
    kids = seed.spawn(pos.shape[1])
    alt = []
    for b, kid in enumerate(kids):
        p = isa_pressure(model.altitude_m + pos[:, b, 2])
        alt.append(isa_altitude(model.baro.apply(p, rate, np.random.default_rng(kid))) - model.altitude_m)
    z = np.stack(alt, axis=1)
    h = z[:, 1:] - z[:, :1]
    truth = pos[:, 1:, 2] - pos[:, :1, 2]
    win = frames_time - frames_time[0] <= window_s
    return h - (h[win] - truth[win]).mean(axis=0)


def synthesize_features(motion: Any, model: RealisticModel | None = None,
                        seed: int | np.random.SeedSequence | None = 0,
                        sensors: Sequence[str] | str | None = None) -> RealisticFeatures:
    """Realistic features of every frame of ``motion`` (see the module docstring).

    Parameters
    ----------
    motion : an :class:`inertia.body.Motion` with body-model segment names, finite at every frame.
    model : the sensors' error models (default :class:`RealisticModel`: BMI160 calibrated, VQF 9D offline).
    seed : makes the output reproducible.
    sensors : the sensor subset (default all five; the pelvis is the reference).
    """
    model = RealisticModel() if model is None else model
    sub = check_sensors(sensors)
    if not (np.isfinite(motion.positions).all() and np.isfinite(motion.orientations).all()):
        raise ValidationError("realistic features need a motion finite at every frame (cut its gaps first)")
    ss = seed if isinstance(seed, np.random.SeedSequence) else np.random.SeedSequence(seed)
    k_imu, k_uwb, k_baro = ss.spawn(3)
    ideal = ideal_features(motion, sub)
    n_w = round(model.warmup_s * float(motion.rate))
    ext = _with_warmup(motion, n_w)
    window = (n_w - 0.5) / float(motion.rate) if n_w else model.align_window_s
    t = np.asarray(ext.time, dtype=np.float64)
    q, offsets = _orientations(ext, model, k_imu, ideal_features(ext, sub), t, window)
    pos = _sensor_positions(ext, sub)
    ranges, frac = _ranges(ext, model, k_uwb, sub, pos, n_w)
    heights = _heights(model, k_baro, pos, float(motion.rate), t, window)
    return RealisticFeatures(Features(sub, q[n_w:], ranges[n_w:], heights[n_w:]), ideal, frac, offsets)


def _with_warmup(motion: Any, n_w: int) -> Any:
    """``motion`` with ``n_w`` frames of its first pose held still before it (times continue backwards)."""
    if n_w == 0:
        return motion
    rate = float(motion.rate)
    t0 = float(np.asarray(motion.time)[0])
    hold = np.arange(-n_w, 0) / rate + t0
    return dc_replace(motion, orientations=np.concatenate([np.repeat(motion.orientations[:1], n_w, 0),
                                                           motion.orientations]),
                      positions=np.concatenate([np.repeat(motion.positions[:1], n_w, 0), motion.positions]),
                      time=np.concatenate([hold, np.asarray(motion.time, dtype=np.float64)]), translations=None)


def mix_features(ideal: Features, real: Features, realistic: Sequence[str] | str) -> Features:
    """Features with the types in ``realistic`` (``ro``, ``rr``, ``rh``; the pelvis orientation counts as RO) from
    ``real`` and the others from ``ideal``: the error budget replaces one type at a time."""
    names = {s.strip() for s in realistic.split(",")} if isinstance(realistic, str) else set(realistic)
    bad = names - {"ro", "rr", "rh", ""}
    if bad:
        raise ValidationError(f"realistic feature types must be among ro, rr, rh; got {sorted(bad)}")
    if ideal.sensors != real.sensors or ideal.n_frames != real.n_frames:
        raise ValidationError("ideal and realistic features must have the same sensors and frames")
    return Features(ideal.sensors, real.orientations if "ro" in names else ideal.orientations,
                    real.ranges if "rr" in names else ideal.ranges,
                    real.heights if "rh" in names else ideal.heights)


def feature_table(db: Any, motion_of: Callable[[int], Any], model: RealisticModel | None = None, seed: int = 0,
                  progress: Callable[[int, int], None] | None = None) -> tuple[Features, dict[str, Any]]:
    """Realistic features of every database row (``db``: a :class:`~inertia.reconstruct.database.ShapeDatabase`),
    all five sensors, row order; and a summary (NLOS shares, heading offsets).

    ``motion_of(i)`` gives recording ``i``'s motion (the protocols read the files); recording ``i`` draws from
    child ``i`` of ``SeedSequence(seed)``, so a row's features do not depend on the other recordings."""
    n = db.n_rows
    b = len(SENSORS)
    q = np.empty((n, b, 4))
    r = np.empty((n, b * (b - 1) // 2))
    h = np.empty((n, b - 1))
    kids = np.random.SeedSequence(seed).spawn(len(db.recordings))
    nlos: dict[str, float] = {}
    frames = 0
    recs = np.unique(db.recording)
    for done, rec in enumerate(recs, 1):
        rows = np.flatnonzero(db.recording == rec)
        res = synthesize_features(motion_of(int(rec)), model, kids[int(rec)])
        fr = db.frame[rows]
        q[rows], r[rows], h[rows] = res.features.orientations[fr], res.features.ranges[fr], res.features.heights[fr]
        for k, v in res.nlos_fraction.items():
            nlos[k] = nlos.get(k, 0.0) + v * len(rows)
        frames += len(rows)
        if progress is not None:
            progress(done, len(recs))
    table = Features(SENSORS, q, r, h)
    summary = {"nlos_fraction": {k: v / max(frames, 1) for k, v in nlos.items()}, "seed": seed,
               "model": (model or RealisticModel()).to_dict(), "errors": feature_errors(table, db.features())}
    return table, summary


def feature_errors(real: Features, ideal: Features) -> dict[str, Any]:
    """Mean errors of realistic against ideal features: per sensor the orientation (deg, the pelvis's absolute one
    and the others' relative to it, eq. 5.16), per pair the range (m, mean and mean absolute), per sensor the
    height (m, mean absolute)."""
    deg = 180.0 / np.pi
    pel = deg * rot.angle_between(real.reference, ideal.reference)
    rel = deg * rot.angle_between(real.relative_orientations(), ideal.relative_orientations())
    out: dict[str, Any] = {"orientation_deg": {real.sensors[0]: float(pel.mean()),
                                               **{s: float(rel[:, b].mean()) for b, s in
                                                  enumerate(real.sensors[1:])}}}
    if real.ranges is not None and ideal.ranges is not None:
        d = real.ranges - ideal.ranges
        out["range_bias_m"] = {f"{a}-{b}": float(d[:, i].mean()) for i, (a, b) in
                               enumerate(sensor_pairs(real.sensors))}
        out["range_abs_m"] = float(np.abs(d).mean())
    if real.heights is not None and ideal.heights is not None:
        out["height_abs_m"] = {s: float(np.abs(real.heights[:, b] - ideal.heights[:, b]).mean())
                               for b, s in enumerate(real.sensors[1:])}
    return out


def table_source(table: Features, ideal_types: Sequence[str] = ()) -> Callable[[Any, NDArray[np.int64],
                                                                                 Sequence[str]], Features]:
    """A feature source (:data:`inertia.reconstruct.evaluate.FeatureSource`) reading rows of ``table`` (all rows
    of the database, :func:`feature_table`); the types in ``ideal_types`` come from the database instead."""
    real_types = [f for f in ("ro", "rr", "rh") if f not in set(ideal_types)]

    def source(db: Any, rows: NDArray[np.int64], sensors: Sequence[str]) -> Features:
        rows = np.asarray(rows, dtype=np.int64)
        real = Features(table.sensors, table.orientations[rows], table.ranges[rows],
                        table.heights[rows]).subset(sensors)
        return mix_features(db.features(rows, sensors), real, real_types)

    return source
