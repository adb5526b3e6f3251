"""Virtual body-worn sensors from motion capture: :func:`virtual_imu` (a whole motion) and
:func:`synthesize_segment` (plain arrays of one segment).

For every placement the segment's pose is made continuous (:class:`inertia.sensors.imu.PoseTrajectory`: quintic
position spline, rotation spline) and evaluated at the sensor's sample times ``t0 + k / rate`` inside the mocap
span; the ideal signals (accelerometer specific force, gyroscope, magnetometer, barometer) are computed there
and then corrupted by the error model (:mod:`inertia.sensors.noise`). With timestamp jitter the truth is evaluated
at the jittered sampling instants while the stream keeps the nominal time stamps.

Randomness: one ``seed`` gives the whole output; each sensor and each channel draws from its own child of
``numpy.random.SeedSequence(seed)``, so adding a sensor or a channel does not change the others.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from inertia.core import rotations
from inertia.core.errors import ValidationError
from inertia.core.results import ResultMixin
from inertia.core.stream import Channel, SensorStream
from inertia.sensors.barometer import barometer
from inertia.sensors.imu import PoseTrajectory, sample_pose, sample_times, specific_force
from inertia.sensors.magnetometer import EarthField, MagneticEnvironment, magnetometer
from inertia.sensors.noise import ImuNoise, jitter_offsets, preset
from inertia.sensors.placement import Placement, _tuple4, placements_by_name
from inertia.sensors.uwb import UwbModel, uwb_range

__all__ = ["CHANNELS", "VirtualSignals", "synthesize_segment", "virtual_imu"]

CHANNELS = ("acc", "gyr", "mag", "baro")
"""Measured channels a virtual sensor can produce."""

_UNITS = {"acc": ("m/s^2", "sensor"), "gyr": ("rad/s", "sensor"), "mag": ("uT", "sensor"), "baro": ("Pa", "none")}
_CHILD = {"acc": 0, "gyr": 1, "mag": 2, "baro": 3, "jitter": 4}


@dataclass
class VirtualSignals(ResultMixin):
    """Signals of one virtual sensor at ``time`` (s, ``(m,)``, nominal stamps).

    ``acc`` (m/s², sensor frame), ``gyr`` (rad/s, sensor), ``mag`` (µT, sensor), ``baro`` (Pa) — ``None`` when not
    requested; ``quat`` (true sensor-to-world orientation, ``(m, 4)``) and ``pos`` (true position, world m) at the
    sampling instants ``sample_time`` (= ``time`` without jitter)."""

    time: NDArray[np.float64]
    sample_time: NDArray[np.float64]
    quat: NDArray[np.float64]
    pos: NDArray[np.float64]
    acc: NDArray[np.float64] | None = None
    gyr: NDArray[np.float64] | None = None
    mag: NDArray[np.float64] | None = None
    baro: NDArray[np.float64] | None = None


_PEAK_FLOATS_PER_SAMPLE = 40
"""Peak working floats per sample and sensor of :func:`virtual_imu` (33 measured by tracemalloc, with a margin)."""


def _available_bytes() -> int | None:
    """Physical memory available now (bytes), or ``None`` where the platform does not say (not Linux)."""
    import os

    try:
        return int(os.sysconf("SC_AVPHYS_PAGES")) * int(os.sysconf("SC_PAGE_SIZE"))
    except (AttributeError, ValueError, OSError):
        return None


def _check_size(time: NDArray[np.float64], rate: float, n_sensors: int) -> None:
    """Refuse a synthesis whose working memory would exceed what the machine has (instead of running out)."""
    if time.size == 0 or not np.isfinite(rate) or rate <= 0:
        return
    n = int((time[-1] - time[0]) * rate) + 1
    need = n * max(n_sensors, 1) * 8 * _PEAK_FLOATS_PER_SAMPLE
    have = _available_bytes()
    if have is not None and need > have:
        raise ValidationError(
            f"rate {rate:g} Hz over the motion's {time[-1] - time[0]:g} s gives {n:,} samples per sensor for "
            f"{n_sensors} sensors: about {need / 2**30:.1f} GiB of working memory, more than the "
            f"{have / 2**30:.1f} GiB available; lower the rate or synthesise a slice of the motion")


def _rngs(seed: int | np.random.SeedSequence | None, n: int) -> list[np.random.SeedSequence]:
    ss = seed if isinstance(seed, np.random.SeedSequence) else np.random.SeedSequence(seed)
    return ss.spawn(n)


def synthesize_segment(
    time: ArrayLike,
    positions: ArrayLike,
    orientations: ArrayLike,
    rate: float,
    *,
    offset: ArrayLike = (0.0, 0.0, 0.0),
    mount: ArrayLike = (1.0, 0.0, 0.0, 0.0),
    noise: ImuNoise | str | None = "default",
    seed: int | np.random.SeedSequence | None = None,
    channels: Sequence[str] = CHANNELS,
    magnetic: MagneticEnvironment | EarthField | None = None,
    altitude_m: float = 0.0,
    position_degree: int = 5,
    orientation: str = "spline",
    lowpass_hz: float | None = None,
) -> VirtualSignals:
    """Virtual sensor on one segment given as plain arrays.

    Parameters
    ----------
    time : ``(n,)`` s; positions : ``(n, 3)`` m world (segment origin); orientations : ``(n, 4)``
        segment-to-world ``[w, x, y, z]``; all finite.
    rate : sensor rate, Hz (samples at ``time[0] + k / rate`` inside the mocap span).
    offset, mount : the sensor's position (m, segment frame) and sensor-to-segment rotation.
    noise : an :class:`~inertia.sensors.noise.ImuNoise`, a preset name (``"default"`` = MPU-9250), or
        ``None`` for ideal signals.
    seed : makes the noise reproducible.
    channels : subset of ``("acc", "gyr", "mag", "baro")``.
    magnetic : Earth field + disturbances (default :data:`~inertia.sensors.magnetometer.BROAD_LAB_FIELD`).
    altitude_m : altitude of the world's z = 0 for the barometer.
    position_degree, orientation, lowpass_hz : resampling/differentiation (see :mod:`inertia.sensors.imu`).
    """
    bad = set(channels) - set(CHANNELS)
    if bad:
        raise ValidationError(f"unknown channels {sorted(bad)}; choose from {CHANNELS}")
    model = preset(noise)
    traj = PoseTrajectory(time, positions, orientations, position_degree=position_degree, orientation=orientation,
                          lowpass_hz=lowpass_hz, offset=offset)
    t_nom = sample_times(*traj.span, rate)
    kids = _rngs(seed, len(_CHILD))
    jit = jitter_offsets(t_nom.size, rate, model.timestamp_jitter, np.random.default_rng(kids[_CHILD["jitter"]]))
    t_s = np.clip(t_nom + jit, *traj.span)
    mount_q = np.asarray(_tuple4(mount, "mount"))
    ev = sample_pose(traj, t_s)
    q_s = rotations.multiply(ev["quat"], mount_q)
    pos = ev["pos"]
    out = VirtualSignals(time=t_nom, sample_time=t_s, quat=q_s, pos=pos)
    ideal: dict[str, NDArray[np.float64]] = {}
    if "acc" in channels:
        ideal["acc"] = specific_force(ev["acc"], q_s)
    if "gyr" in channels:
        ideal["gyr"] = rotations.rotate_inverse(mount_q, ev["gyr"])
    if "mag" in channels:
        ideal["mag"] = magnetometer(pos, q_s, magnetic)
    if "baro" in channels:
        ideal["baro"] = barometer(pos, altitude_m=altitude_m)
    for ch, y in ideal.items():
        cn = model.channel(ch)
        setattr(out, ch, y if cn.is_ideal else cn.apply(y, rate, np.random.default_rng(kids[_CHILD[ch]])))
    return out


def _normalise_placements(placements: Sequence[Placement] | Mapping[str, str] | Sequence[str]) -> list[Placement]:
    if isinstance(placements, Mapping):
        return [Placement(name, seg) for name, seg in placements.items()]
    out = [p if isinstance(p, Placement) else Placement(str(p), str(p)) for p in placements]
    if not out:
        raise ValidationError("virtual_imu() needs at least one placement")
    placements_by_name(out)
    return out


def virtual_imu(
    motion: Any,
    placements: Sequence[Placement] | Mapping[str, str] | Sequence[str],
    rate: float,
    noise: ImuNoise | str | None = "default",
    seed: int | None = None,
    *,
    channels: Sequence[str] = CHANNELS,
    magnetic: MagneticEnvironment | EarthField | None = None,
    altitude_m: float = 0.0,
    uwb_pairs: Sequence[tuple[str, str]] = (),
    uwb: UwbModel | None = None,
    truth: bool = True,
    position_degree: int = 5,
    orientation: str = "spline",
    lowpass_hz: float | None = None,
) -> SensorStream:
    """Virtual IMUs on a :class:`inertia.body.motion.Motion` (anything with ``time``, ``positions``
    ``(n, S, 3)``, ``orientations`` ``(n, S, 4)`` and ``segment_index(name)``), sampled at ``rate`` Hz.

    ``placements``: :class:`Placement` objects, a ``{sensor: segment}`` mapping, or segment names (a sensor at
    each segment origin, named after it). Channels per sensor: ``"<name>.acc"`` (m/s², sensor frame),
    ``".gyr"`` (rad/s), ``".mag"`` (µT), ``".baro"`` (Pa), and with ``truth`` the noise-free ``".quat"``
    (sensor-to-world, kind quat, frame world) and ``".pos"`` (m, world). ``uwb_pairs``: ``(a, b)`` sensor names
    giving ``"<a>-<b>.range"`` (m) with the ``uwb`` model (default :class:`UwbModel`; ranges use the true sensor
    positions at the nominal times). Other parameters as :func:`synthesize_segment`.
    """
    pls = _normalise_placements(placements)
    model = preset(noise)
    time = np.asarray(motion.time, dtype=np.float64)
    _check_size(time, float(rate), len(pls))
    kids = _rngs(seed, len(pls) + 1)
    chans: dict[str, Channel] = {}
    truth_pos: dict[str, NDArray[np.float64] | None] = {}
    t_nom: NDArray[np.float64] | None = None
    for pl, kid in zip(pls, kids, strict=False):
        i = motion.segment_index(pl.segment)
        sig = synthesize_segment(time, motion.positions[:, i], motion.orientations[:, i], rate, offset=pl.offset,
                                 mount=pl.rotation, noise=model, seed=kid, channels=channels, magnetic=magnetic,
                                 altitude_m=altitude_m, position_degree=position_degree, orientation=orientation,
                                 lowpass_hz=lowpass_hz)
        t_nom = sig.time
        for ch in channels:
            unit, frame = _UNITS[ch]
            chans[f"{pl.name}.{ch}"] = Channel(getattr(sig, ch), unit, frame, kind=ch)
        if truth:
            chans[f"{pl.name}.quat"] = Channel(sig.quat, "1", "world", kind="quat")
            chans[f"{pl.name}.pos"] = Channel(sig.pos, "m", "world", kind="pos")
        truth_pos[pl.name] = sig.pos if model.timestamp_jitter == 0 else None  # jittered: re-evaluate at t_k
    assert t_nom is not None
    if uwb_pairs:
        um = UwbModel() if uwb is None else uwb
        rng = np.random.default_rng(kids[-1])
        byname = {p.name: p for p in pls}
        for a, b in uwb_pairs:
            if a not in byname or b not in byname:
                raise ValidationError(f"UWB pair ({a!r}, {b!r}) names an unknown sensor")
            kw = {"position_degree": position_degree, "orientation": orientation, "lowpass_hz": lowpass_hz}
            pa = truth_pos[a] if truth_pos[a] is not None else _nominal_pos(motion, byname[a], t_nom, **kw)
            pb = truth_pos[b] if truth_pos[b] is not None else _nominal_pos(motion, byname[b], t_nom, **kw)
            r, _ = uwb_range(pa, pb, um, rng=rng)
            chans[f"{a}-{b}.range"] = Channel(r, "m", "none", kind="range")
    meta: dict[str, Any] = {
        "format": "inertia.virtual_imu",
        "source": str(getattr(motion, "source", "") or ""),
        "labels": dict(getattr(motion, "labels", {}) or {}),
        "mocap_rate": float(getattr(motion, "rate", 0.0) or 0.0),
        "noise": model.to_dict(),
        "seed": seed,
        "placements": [p.to_dict() for p in pls],
        "magnetic": (magnetic.to_dict() if isinstance(magnetic, EarthField) else
                     (magnetic.earth.to_dict() if isinstance(magnetic, MagneticEnvironment) else None)),
        "altitude_m": altitude_m,
        "resampling": {"position_degree": position_degree, "orientation": orientation, "lowpass_hz": lowpass_hz},
    }
    return SensorStream(t_nom, chans, rate=rate, metadata=meta)


def _nominal_pos(motion: Any, pl: Placement, t: NDArray[np.float64], **kw: Any) -> NDArray[np.float64]:
    i = motion.segment_index(pl.segment)
    traj = PoseTrajectory(motion.time, motion.positions[:, i], motion.orientations[:, i], offset=pl.offset, **kw)
    return traj.position(t)
