"""Pipelines for :func:`inertia.batch.run_batch`: picklable callables ``path -> result with save(path)``."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from os import PathLike
from pathlib import Path
from typing import Any

from inertia.core.errors import ValidationError
from inertia.core.stream import SensorStream

__all__ = ["OrientationPipeline"]


@dataclass(frozen=True)
class OrientationPipeline:
    """Read a recording and estimate its IMU's orientation (:func:`inertia.orientation.api.estimate_orientation`).

    Parameters are those of ``estimate_orientation`` (checked here, once, not per file); ``stream`` picks a stream
    of a recording with several (default: the first, as ``inertia orientation estimate`` does); ``resample_hz``
    resamples an irregular recording first (Hz); ``reference`` names a reference orientation channel of the
    recording (``[w, x, y, z]`` sensor to earth, e.g. BROAD's ``opt.quat``), against which the estimate's
    total/heading/inclination RMSE (deg, :func:`inertia.orientation.metrics.broad_errors` over every sample) is put
    in the result's ``metadata["reference_errors"]`` (heading is meaningful only when the reference's earth frame
    is the estimate's: 9D ENU). The result is a stream with ``<sensor>.quat`` (``[w, x, y, z]``, sensor to earth;
    frame ``ENU`` for 9D, ``world`` for 6D).

    Examples
    --------
    >>> from inertia.batch import OrientationPipeline
    >>> OrientationPipeline(method="madgwick", beta=0.05).get_params()["beta"]
    0.05
    """

    method: str = "vqf"
    sensor: str | None = None
    use_mag: bool = True
    offline: bool = False
    beta: float = 0.1
    variant: str = "original_c"
    stream: str | None = None
    resample_hz: float | None = None
    reference: str | None = None

    def __post_init__(self) -> None:
        from inertia.orientation.api import METHODS, method_params

        if self.method not in METHODS:
            raise ValidationError(f"unknown orientation method {self.method!r}; known: {', '.join(METHODS)}")
        method_params(self.method, None, offline=self.offline, beta=self.beta, variant=self.variant)
        if self.resample_hz is not None and not (math.isfinite(self.resample_hz) and self.resample_hz > 0):
            raise ValidationError(f"resample_hz must be a positive number of Hz (CLI --resample HZ), got "
                                  f"{self.resample_hz!r}")

    def get_params(self) -> dict[str, Any]:
        """The parameters (what a batch's completion record stores and compares)."""
        return asdict(self)

    def __call__(self, path: str | PathLike[str]) -> SensorStream:
        """The orientation stream of the recording at ``path`` (see the class docstring)."""
        from inertia.io.open import open_recording
        from inertia.orientation.api import estimate_orientation

        streams = open_recording(Path(path))
        if self.stream is None:
            stream = next(iter(streams.values()))
        elif self.stream in streams:
            stream = streams[self.stream]
        else:
            raise ValidationError(f"{str(path)!r} has no stream {self.stream!r}; it has {', '.join(streams)}")
        if self.resample_hz is not None:
            stream = stream.resample(self.resample_hz)
        if self.reference is not None and self.reference not in stream:
            raise ValidationError(f"{str(path)!r} has no reference channel {self.reference!r} (CLI --reference); "
                                  f"its quaternion channels: {', '.join(_quat_channels(stream)) or 'none'}")
        result = estimate_orientation(stream, self.method, sensor=self.sensor, use_mag=self.use_mag,
                                    offline=self.offline, beta=self.beta, variant=self.variant)
        if self.reference is None:
            return result
        return _with_reference_errors(result, stream, self.reference)


def _quat_channels(stream: SensorStream) -> list[str]:
    return [nm for nm in stream.channel_names if stream.channel(nm).kind == "quat"]


def _with_reference_errors(result: SensorStream, stream: SensorStream, reference: str) -> SensorStream:
    """``result`` with ``metadata["reference_errors"]``: the RMSE (deg) of its quaternion against ``reference``."""
    from inertia.orientation.metrics import broad_errors

    quat = next(nm for nm in result.channel_names if nm.endswith(".quat"))
    ref = stream.channel(reference)
    if ref.kind != "quat" or ref.width != 4:
        raise ValidationError(f"--reference {reference!r} is not a quaternion channel (kind {ref.kind!r}, "
                              f"{ref.width} components); quaternion channels: {', '.join(_quat_channels(stream))}")
    errors = broad_errors(result[quat], ref.data).to_dict()
    return result.replace(metadata={**result.metadata, "reference_errors": {"reference": reference, **errors}})
