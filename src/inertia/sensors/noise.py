"""Error models of virtual MEMS sensors, one :class:`ChannelNoise` per channel, grouped in :class:`ImuNoise`.

Applied to an ideal signal ``y`` (``(n, k)`` at ``rate`` Hz), in this order (:meth:`ChannelNoise.apply`):

1. scale factor and misalignment: ``y ← (I + diag(s)) (I + M) y`` with per-axis scale errors ``s`` (fixed
   ``scale_factor`` + drawn ``N(0, scale_factor_std²)``) and off-diagonal cross-axis terms ``M`` drawn
   ``N(0, misalignment_std²)`` (rad, ~ the datasheet's cross-axis sensitivity);
2. bias: fixed ``bias`` + a turn-on bias drawn ``N(0, bias_std²)`` per axis, + a bias-instability process
   (first-order Gauss-Markov of steady-state std ``bias_instability`` and correlation time
   ``bias_correlation_time`` s) + a bias random walk of density ``bias_random_walk`` (unit·√Hz = unit/√s);
3. white noise of one-sided amplitude spectral density ``noise_density`` (unit/√Hz, as datasheets quote it):
   per-sample standard deviation ``σ = noise_density · √(rate / 2)`` (white up to the Nyquist frequency); its
   Allan deviation is ``noise_density / √(2 τ)``. With ``bandwidth`` (Hz) the noise is first shaped by a causal
   2nd-order Butterworth low-pass at that cut-off (the sensor's digital filter): the density stays
   ``noise_density`` in the pass band and the per-sample std becomes ``≈ noise_density · √(1.11 · bandwidth)``;
4. saturation: clip to ``±range``;
5. quantisation: round to multiples of ``resolution`` (the LSB);
6. dropouts: each sample starts a gap with probability ``dropout_probability``; a gap lasts
   ``dropout_length`` samples, all NaN.

Timestamp jitter is a property of the whole sensor (:attr:`ImuNoise.timestamp_jitter`, s): the sensor samples
at ``t_k + e_k``, ``e_k ~ N(0, jitter²)`` (clipped to ±0.4 of a period) while it stamps ``t_k``
(:func:`inertia.sensors.synthesize.virtual_imu` evaluates the truth at the jittered instants).

Presets (:data:`PRESETS`, :func:`preset`): four datasheet parts and one model measured on real still data. The
datasheet figures are typical values at the stated full scale; where a datasheet gives a ± tolerance (turn-on
offset, sensitivity, cross-axis), it is used as one standard deviation (a pessimistic reading: uncalibrated
parts). Consumer datasheets state no bias instability: those entries come from BROAD's still phases (measured in
``docs/sensors.md``) and are marked "measured". The MPU-9250 accelerometer figures were checked against
PS-MPU-9250A-01 rev 1.0, table 2 (noise PSD 300 µg/√Hz, zero-g ±60 mg x/y and ±80 mg z, sensitivity ±3 %,
cross-axis ±2 %, 2048 LSB/g at ±16 g) and its magnetometer resolution (0.15 µT/LSB at 16 bit); the other parts'
figures were written down from recollection of the cited tables: verify before relying on one, and mark every
figure you change.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field, replace
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from inertia.core.errors import ValidationError
from inertia.core.results import ResultMixin
from inertia.core.units import STANDARD_GRAVITY

__all__ = [
    "PRESETS",
    "BROAD_AKTOS",
    "BMI160",
    "BMI270",
    "LSM6DSO",
    "MPU9250",
    "ChannelNoise",
    "ImuNoise",
    "jitter_offsets",
    "preset",
]

_DEG = np.pi / 180.0
_UG = STANDARD_GRAVITY * 1e-6
_MG = STANDARD_GRAVITY * 1e-3


def _seedseq(rng: np.random.Generator | int | None) -> np.random.Generator:
    return rng if isinstance(rng, np.random.Generator) else np.random.default_rng(rng)


@dataclass(frozen=True)
class ChannelNoise(ResultMixin):
    """Error model of one channel (units: the channel's SI unit, e.g. m/s² or rad/s; see the module docstring)."""

    noise_density: float = 0.0
    bias: tuple[float, ...] = ()
    bias_std: float = 0.0
    bias_instability: float = 0.0
    bias_correlation_time: float = 100.0
    bias_random_walk: float = 0.0
    scale_factor: tuple[float, ...] = ()
    scale_factor_std: float = 0.0
    misalignment_std: float = 0.0
    resolution: float = 0.0
    range: float = float("inf")
    dropout_probability: float = 0.0
    dropout_length: int = 1
    bandwidth: float | None = None

    def __post_init__(self) -> None:
        for nm in ("noise_density", "bias_std", "bias_instability", "bias_random_walk", "scale_factor_std",
                   "misalignment_std", "resolution"):
            v = getattr(self, nm)
            if not (np.isfinite(v) and v >= 0):
                raise ValidationError(f"{nm} must be a finite number >= 0, got {v}")
        if not self.bias_correlation_time > 0:
            raise ValidationError("bias_correlation_time must be > 0 s")
        if not self.range > 0:
            raise ValidationError("range must be > 0")
        if self.bandwidth is not None and not (np.isfinite(self.bandwidth) and self.bandwidth > 0):
            raise ValidationError(f"bandwidth must be a positive number of Hz or None, got {self.bandwidth}")
        if not 0.0 <= self.dropout_probability <= 1.0 or self.dropout_length < 1:
            raise ValidationError("dropout_probability must be in [0, 1] and dropout_length >= 1")
        object.__setattr__(self, "bias", tuple(float(b) for b in self.bias))
        object.__setattr__(self, "scale_factor", tuple(float(b) for b in self.scale_factor))

    @property
    def is_ideal(self) -> bool:
        return self == ChannelNoise()

    def white_std(self, rate: float) -> float:
        """Per-sample std of the (unfiltered) white noise at ``rate`` Hz: ``noise_density · √(rate/2)``."""
        return float(self.noise_density * np.sqrt(rate / 2.0))

    def apply(self, y: ArrayLike, rate: float, rng: np.random.Generator | int | None = None) -> NDArray[np.float64]:
        """The ideal signal ``y`` (``(n,)`` or ``(n, k)``, at ``rate`` Hz) with these errors (a new array)."""
        g = _seedseq(rng)
        x = np.array(y, dtype=np.float64, copy=True)
        scalar = x.ndim == 1
        if scalar:
            x = x[:, None]
        if x.ndim != 2:
            raise ValidationError(f"signal must have shape (n,) or (n, k), got {np.shape(y)}")
        n, k = x.shape
        dt = 1.0 / float(rate)
        # 1. scale factor and misalignment
        s = np.zeros(k)
        if self.scale_factor:
            s += self._per_axis(self.scale_factor, k, "scale_factor")
        if self.scale_factor_std:
            s += self.scale_factor_std * g.standard_normal(k)
        m = np.eye(k)
        if self.misalignment_std and k > 1:
            off = self.misalignment_std * g.standard_normal((k, k))
            np.fill_diagonal(off, 0.0)
            m = m + off
        if np.any(s) or not np.array_equal(m, np.eye(k)):
            x = x @ (np.diag(1.0 + s) @ m).T
        # 2. biases
        b = np.zeros(k)
        if self.bias:
            b += self._per_axis(self.bias, k, "bias")
        if self.bias_std:
            b += self.bias_std * g.standard_normal(k)
        x += b
        if self.bias_instability:
            phi = np.exp(-dt / self.bias_correlation_time)
            drive = self.bias_instability * np.sqrt(1.0 - phi**2) * g.standard_normal((n, k))
            drive[0] = self.bias_instability * g.standard_normal(k)  # start in the stationary distribution
            from scipy.signal import lfilter

            x += lfilter([1.0], [1.0, -phi], drive, axis=0)
        if self.bias_random_walk:
            x += np.cumsum(self.bias_random_walk * np.sqrt(dt) * g.standard_normal((n, k)), axis=0)
        # 3. white noise
        if self.noise_density:
            w = self.white_std(rate) * g.standard_normal((n, k))
            if self.bandwidth is not None and self.bandwidth < 0.5 * rate:
                from scipy.signal import butter, sosfilt

                w = sosfilt(butter(2, self.bandwidth, fs=rate, output="sos"), w, axis=0)
            x += w
        # 4. saturation, 5. quantisation
        if np.isfinite(self.range):
            np.clip(x, -self.range, self.range, out=x)
        if self.resolution:
            x = np.round(x / self.resolution) * self.resolution
        # 6. dropouts
        if self.dropout_probability:
            starts = np.flatnonzero(g.random(n) < self.dropout_probability)
            if starts.size:
                idx = (starts[:, None] + np.arange(self.dropout_length)[None, :]).ravel()
                x[idx[idx < n]] = np.nan
        return x[:, 0] if scalar else x

    @staticmethod
    def _per_axis(v: tuple[float, ...], k: int, name: str) -> NDArray[np.float64]:
        a = np.asarray(v, dtype=np.float64)
        if a.size == 1:
            return np.full(k, a[0])
        if a.size != k:
            raise ValidationError(f"{name} has {a.size} values for a channel of width {k}")
        return a

    def to_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d["bias"] = list(self.bias)
        d["scale_factor"] = list(self.scale_factor)
        if not np.isfinite(self.range):
            d["range"] = None
        return d

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> ChannelNoise:
        d = dict(d)
        if d.get("range") is None:
            d["range"] = float("inf")
        d["bias"] = tuple(d.get("bias", ()))
        d["scale_factor"] = tuple(d.get("scale_factor", ()))
        return cls(**d)


@dataclass(frozen=True)
class ImuNoise(ResultMixin):
    """Error models of a whole sensor: ``acc`` (m/s²), ``gyr`` (rad/s), ``mag`` (µT), ``baro`` (Pa),
    ``timestamp_jitter`` (s, std), the ``part`` it is named after and the ``sources`` of its figures."""

    part: str = "ideal"
    acc: ChannelNoise = field(default_factory=ChannelNoise)
    gyr: ChannelNoise = field(default_factory=ChannelNoise)
    mag: ChannelNoise = field(default_factory=ChannelNoise)
    baro: ChannelNoise = field(default_factory=ChannelNoise)
    timestamp_jitter: float = 0.0
    sources: str = ""

    def __post_init__(self) -> None:
        if not (np.isfinite(self.timestamp_jitter) and self.timestamp_jitter >= 0):
            raise ValidationError("timestamp_jitter must be >= 0 s")

    def channel(self, kind: str) -> ChannelNoise:
        if kind not in ("acc", "gyr", "mag", "baro"):
            raise ValidationError(f"no error model for channel kind {kind!r}")
        return getattr(self, kind)

    def with_(self, **changes: Any) -> ImuNoise:
        """A copy with some fields replaced (e.g. ``MPU9250.with_(timestamp_jitter=1e-4)``)."""
        return replace(self, **changes)

    def to_dict(self) -> dict[str, Any]:
        return {"part": self.part, "acc": self.acc.to_dict(), "gyr": self.gyr.to_dict(), "mag": self.mag.to_dict(),
                "baro": self.baro.to_dict(), "timestamp_jitter": self.timestamp_jitter, "sources": self.sources}

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> ImuNoise:
        return cls(d["part"], *(ChannelNoise.from_dict(d[k]) for k in ("acc", "gyr", "mag", "baro")),
                   timestamp_jitter=d.get("timestamp_jitter", 0.0), sources=d.get("sources", ""))


def jitter_offsets(n: int, rate: float, jitter: float, rng: np.random.Generator | int | None = None
                   ) -> NDArray[np.float64]:
    """Sampling-instant offsets (s, ``(n,)``): ``N(0, jitter²)`` clipped to ±0.4/rate (order is kept)."""
    if jitter <= 0:
        return np.zeros(n)
    g = _seedseq(rng)
    return np.clip(jitter * g.standard_normal(n), -0.4 / rate, 0.4 / rate)


# ---- presets --------------------------------------------------------------------------------------------------
# Magnetometer and barometer entries shared by the presets whose part has none: measured on BROAD's still phases
# (myon aktos-t magnetometer, see BROAD_AKTOS) and the Bosch BMP388 datasheet (BST-BMP388-DS001: relative
# accuracy ±8 Pa, RMS noise 0.03 Pa at the highest oversampling; we take a 1 Pa/√Hz density: ~ 7 Pa rms at 100 Hz,
# the order of the standard-resolution noise), labelled as such in each preset's sources.
_MAG_MEASURED = ChannelNoise(noise_density=0.107, bandwidth=35.0)
# Gauss-Markov bias instability (steady-state std, correlation time 100 s) of the order measured on BROAD's still
# phases (min Allan deviation / 0.664 over τ ≤ 10 s: gyr 5.8e-5 rad/s, acc 2.0e-3 m/s²; ADEV still falling at
# 10 s, so these are upper bounds). Consumer datasheets do not state a bias instability.
_GYR_BI = 5e-5
_ACC_BI = 1e-3
_BARO = ChannelNoise(noise_density=1.0, bias_std=8.0)

MPU9250 = ImuNoise(
    part="InvenSense MPU-9250",
    # PS-MPU-9250A-01 rev 1.0, table 2 (accelerometer; checked): noise power spectral density 300 µg/√Hz, initial zero-g
    # tolerance ±60 mg (x, y; ±80 mg z: we use 60), initial sensitivity tolerance ±3 %, cross-axis ±2 %,
    # full scale ±16 g at 2048 LSB/g.
    acc=ChannelNoise(noise_density=300 * _UG, bias_std=60 * _MG, scale_factor_std=0.03, misalignment_std=0.02,
                     bias_instability=_ACC_BI, resolution=STANDARD_GRAVITY / 2048, range=16 * STANDARD_GRAVITY),
    # table 2 (gyroscope): rate noise spectral density 0.01 °/s/√Hz, initial ZRO tolerance ±5 °/s, sensitivity
    # tolerance ±3 %, cross-axis ±2 %, full scale ±2000 °/s at 16.4 LSB/(°/s). Bias instability: not in the
    # datasheet; of the order measured on BROAD (_GYR_BI).
    gyr=ChannelNoise(noise_density=0.01 * _DEG, bias_std=5 * _DEG, scale_factor_std=0.03, misalignment_std=0.02,
                     bias_instability=_GYR_BI, resolution=_DEG / 16.4, range=2000 * _DEG),
    # AK8963 magnetometer inside the MPU-9250: 0.15 µT/LSB (16 bit), ±4800 µT; noise not specified: BROAD's
    # measured density and bandwidth.
    mag=ChannelNoise(noise_density=_MAG_MEASURED.noise_density, bandwidth=_MAG_MEASURED.bandwidth, resolution=0.15,
                     range=4800.0),
    baro=_BARO,
    sources="InvenSense PS-MPU-9250A-01 rev 1.1 (acc/gyr/AK8963 resolution); bias instability and magnetometer "
            "noise measured on BROAD still phases; barometer after Bosch BMP388 (BST-BMP388-DS001)",
)

BMI160 = ImuNoise(
    part="Bosch BMI160",
    # BST-BMI160-DS000-07 rev 0.8, table 1: acc output noise density 180 µg/√Hz, zero-g offset ±40 mg,
    # sensitivity tolerance and cross-axis taken as 1 % each, ±16 g at 2048 LSB/g.
    acc=ChannelNoise(noise_density=180 * _UG, bias_std=40 * _MG, scale_factor_std=0.01, misalignment_std=0.01,
                     bias_instability=_ACC_BI, resolution=STANDARD_GRAVITY / 2048, range=16 * STANDARD_GRAVITY),
    # gyroscope: output noise density 0.007 °/s/√Hz, zero-rate offset ±3 °/s, sensitivity tolerance ±1 %,
    # cross-axis ±1 %, ±2000 °/s at 16.4 LSB/(°/s).
    gyr=ChannelNoise(noise_density=0.007 * _DEG, bias_std=3 * _DEG, scale_factor_std=0.01, misalignment_std=0.01,
                     bias_instability=_GYR_BI, resolution=_DEG / 16.4, range=2000 * _DEG),
    mag=_MAG_MEASURED,
    baro=_BARO,
    sources="Bosch BST-BMI160-DS000-07 (acc/gyr); bias instability and magnetometer noise measured on BROAD",
)

BMI270 = ImuNoise(
    part="Bosch BMI270",
    # BST-BMI270-DS000: acc output noise density 160 µg/√Hz, zero-g offset ±20 mg, sensitivity error ±0.4 %
    # (we use 0.5 %), cross-axis ±1 %, ±16 g at 2048 LSB/g.
    acc=ChannelNoise(noise_density=160 * _UG, bias_std=20 * _MG, scale_factor_std=0.005, misalignment_std=0.01,
                     bias_instability=_ACC_BI, resolution=STANDARD_GRAVITY / 2048, range=16 * STANDARD_GRAVITY),
    # gyroscope: output noise density 0.008 °/s/√Hz, zero-rate offset ±0.5 °/s, sensitivity error ±0.4 %
    # (we use 0.5 %), cross-axis ±1 %, ±2000 °/s at 16.4 LSB/(°/s).
    gyr=ChannelNoise(noise_density=0.008 * _DEG, bias_std=0.5 * _DEG, scale_factor_std=0.005, misalignment_std=0.01,
                     bias_instability=_GYR_BI, resolution=_DEG / 16.4, range=2000 * _DEG),
    mag=_MAG_MEASURED,
    baro=_BARO,
    sources="Bosch BST-BMI270-DS000 (acc/gyr); bias instability and magnetometer noise measured on BROAD",
)

LSM6DSO = ImuNoise(
    part="ST LSM6DSO",
    # ST DS12140 (LSM6DSO datasheet), table 3: acc noise density 70 µg/√Hz (high-performance mode), zero-g
    # level offset ±20 mg, sensitivity tolerance ±1 % (we use 1 %), ±16 g at 0.488 mg/LSB.
    acc=ChannelNoise(noise_density=70 * _UG, bias_std=20 * _MG, scale_factor_std=0.01, misalignment_std=0.01,
                     bias_instability=_ACC_BI, resolution=0.488 * _MG, range=16 * STANDARD_GRAVITY),
    # gyroscope: rate noise density 3.8 mdps/√Hz (high-performance), zero-rate level ±1 °/s, sensitivity
    # tolerance ±1 %, ±2000 °/s at 70 mdps/LSB.
    gyr=ChannelNoise(noise_density=0.0038 * _DEG, bias_std=1 * _DEG, scale_factor_std=0.01, misalignment_std=0.01,
                     bias_instability=_GYR_BI, resolution=0.070 * _DEG, range=2000 * _DEG),
    mag=_MAG_MEASURED,
    baro=_BARO,
    sources="ST DS12140 LSM6DSO (acc/gyr); bias instability and magnetometer noise measured on BROAD",
)

BROAD_AKTOS = ImuNoise(
    part="myon aktos-t (measured on BROAD)",
    # Median over BROAD's 10 undisturbed trials of the still runs (movement false and still by detect_still,
    # >= 5 s; 285.7 Hz; `python benchmarks/virtual_sensors.py --still`, see docs/sensors.md): noise densities
    # from Welch PSDs (median over 1-20 Hz): gyr 1.46e-4 rad/s/√Hz, acc 4.49e-3 m/s²/√Hz, mag 0.107 µT/√Hz with
    # a roll-off above ~ 20-50 Hz (the magnetometer is band-limited: std 0.69 µT, not 0.107·√142.9 = 1.28 µT).
    # Per-run gyro means are ~ 2.6e-3 rad/s: left out (a residual bias after the dataset's calibration varies
    # per trial; add bias_std if wanted).
    acc=ChannelNoise(noise_density=4.49e-3, bias_instability=_ACC_BI),
    gyr=ChannelNoise(noise_density=1.46e-4, bias_instability=_GYR_BI),
    mag=_MAG_MEASURED,
    baro=_BARO,
    sources="measured on BROAD still phases (docs/sensors.md); no datasheet",
)

PRESETS: dict[str, ImuNoise] = {
    "ideal": ImuNoise(),
    "mpu9250": MPU9250,
    "bmi160": BMI160,
    "bmi270": BMI270,
    "lsm6dso": LSM6DSO,
    "broad-aktos": BROAD_AKTOS,
}
"""Named error models; ``"default"`` in :func:`preset` is the MPU-9250."""


def preset(name: str | ImuNoise | None) -> ImuNoise:
    """An error model by name (``"default"`` = MPU-9250, ``"ideal"``/``None`` = no errors) or as given."""
    if name is None:
        return PRESETS["ideal"]
    if isinstance(name, ImuNoise):
        return name
    key = str(name).lower().replace("_", "-").replace(" ", "")
    if key == "default":
        key = "mpu9250"
    key = {"mpu-9250": "mpu9250", "lsm6-dso": "lsm6dso"}.get(key, key)
    if key not in PRESETS:
        raise ValidationError(f"unknown noise preset {name!r}; known: default, {', '.join(PRESETS)}")
    return PRESETS[key]
