"""acti-motus (the Python successor of Acti4, NRCWE / SENS), run on inertia's accelerometers as a peer.

acti-motus classifies 1 s epochs from a thigh accelerometer (required) and optionally a trunk one, in g, in its
own axis convention (read from its code, ``actimotus.classifications.sensor``: ``inclination = arccos(x/|a|)``,
``direction = -arcsin(z/|a|)``): ``x`` along the segment pointing up (to the hip / the head) when upright and
``z`` into the body (a device lying face-down on the skin: posterior on the front of the thigh, anterior on the
back). It resamples to 30 Hz itself (FFT). A sensor in another frame is rotated first by a rotation ``R``
(rows: acti-motus's ``x, y, z`` in the sensor's axes) found from labelled postures of *training* data
(:func:`thigh_axes`, :func:`trunk_axes`), so the peer gets no more than the thesis's classifier, whose p-feature
axis also comes from training subjects' standing samples.

Its epochs become inertia's classes: ``walk``, ``slow-walk``, ``fast-walk``, ``stairs``, ``run`` -> walk;
``stand``, ``shuffle`` (standing with small steps) -> stand; ``sit`` -> sit; ``lie`` -> lie; everything else
(``bicycle``, ``row``, ``kneel``, ``squat``, ``non-wear``) -> null. Epoch ``k`` is the window centred on second
``k`` (its ``Features.get_tensor``), so a sample at time ``t`` takes the epoch ``round(t)``.

Needs the ``actimotus`` extra (``pip install "inertia[actimotus]"``; it requires numpy >= 2.2.6 and pandas).
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from inertia.core.errors import ValidationError
from inertia.core.results import ResultMixin
from inertia.core.units import STANDARD_GRAVITY, as_vectors

__all__ = ["ACTI_MOTUS_CLASSES", "ActiMotusOutput", "available", "classify_acti_motus", "thigh_axes", "trunk_axes"]

ACTI_MOTUS_CLASSES = {"walk": "walk", "slow-walk": "walk", "fast-walk": "walk", "stairs": "walk", "run": "walk",
                      "stand": "stand", "shuffle": "stand", "sit": "sit", "lie": "lie"}
"""acti-motus activity -> inertia class; any other activity (bicycle, row, kneel, squat, non-wear) is null."""


def available() -> bool:
    """Whether acti-motus is installed."""
    try:
        import actimotus  # noqa: F401
    except ImportError:
        return False
    return True


def _signed_axis(mean: NDArray[np.float64], exclude: int | None = None) -> NDArray[np.float64]:
    m = mean.copy()
    if exclude is not None:
        m[exclude] = 0.0
    k = int(np.argmax(np.abs(m)))
    v = np.zeros(3)
    v[k] = np.sign(m[k]) or 1.0
    return v


def _axes(upright: ArrayLike, other: ArrayLike, z_sign: float, what: str) -> NDArray[np.float64]:
    up = np.nanmean(as_vectors(upright, f"{what} upright samples", "m/s^2"), axis=0)
    ot = np.nanmean(as_vectors(other, f"{what} samples of the second posture", "m/s^2"), axis=0)
    if not (np.all(np.isfinite(up)) and np.all(np.isfinite(ot))):
        raise ValidationError(f"{what}: no finite samples of a posture to find the axes from")
    x = _signed_axis(up)
    z = z_sign * _signed_axis(ot, exclude=int(np.flatnonzero(x)[0]))
    y = np.cross(z, x)
    return np.vstack([x, y, z]) + 0.0  # no -0.0 in the JSON


def thigh_axes(stand: ArrayLike, sit: ArrayLike) -> NDArray[np.float64]:
    """Rotation (3, 3) from a thigh sensor's axes to acti-motus's, from standing and sitting samples (m/s^2).

    ``x``: the sensor axis closest to gravity's reaction when standing, signed to read +1 g; ``z`` (into the
    thigh, posterior): of the other two, the axis with the largest mean when sitting (the thigh's front then
    faces up), signed to read -1 g; ``y = z x x`` (right-handed).
    """
    return _axes(stand, sit, -1.0, "thigh")


def trunk_axes(stand: ArrayLike, lie: ArrayLike) -> NDArray[np.float64]:
    """Rotation (3, 3) from a trunk sensor's axes to acti-motus's, from standing and lying samples (m/s^2).

    ``x`` as for the thigh; ``z`` (into the body from the back, anterior): of the other two, the axis with the
    largest mean when lying (on the back the chest faces up), signed to read +1 g; ``y = z x x``.
    """
    return _axes(stand, lie, 1.0, "trunk")


@dataclass
class ActiMotusOutput(ResultMixin):
    """acti-motus's labels of one recording.

    Attributes
    ----------
    labels
        ``(n,)`` inertia class per input sample (``""`` null).
    epochs
        acti-motus's own activity per 1 s epoch.
    notes
        Its log messages (warnings: default angles used, no walking found, ...).
    """

    labels: NDArray[np.str_]
    epochs: list[str]
    notes: list[str] = field(default_factory=list)


class _Collect(logging.Handler):
    def __init__(self) -> None:
        super().__init__(logging.WARNING)
        self.messages: list[str] = []

    def emit(self, record: logging.LogRecord) -> None:
        self.messages.append(record.getMessage())


def _frame(acc: ArrayLike, rot: ArrayLike, rate_hz: float, name: str):
    import pandas as pd

    a = as_vectors(acc, name, "m/s^2")
    r = np.asarray(rot, dtype=np.float64)
    if r.shape != (3, 3) or not np.allclose(r @ r.T, np.eye(3), atol=1e-6):
        raise ValidationError(f"{name}: the axes must be a (3, 3) rotation, got {r.tolist()}")
    g = (a @ r.T) / STANDARD_GRAVITY
    idx = pd.date_range("2000-01-01", periods=a.shape[0], freq=pd.Timedelta(seconds=1.0 / rate_hz), tz="UTC",
                        name="datetime")
    return pd.DataFrame(g, index=idx, columns=["acc_x", "acc_y", "acc_z"]), idx


def classify_acti_motus(thigh: ArrayLike, rate_hz: float, *, thigh_rotation: ArrayLike,
                        trunk: ArrayLike | None = None, trunk_rotation: ArrayLike | None = None) -> ActiMotusOutput:
    """Label every sample of a recording with acti-motus (its default configuration, no auto-calibration).

    Parameters
    ----------
    thigh, trunk
        ``(n, 3)`` acceleration (m/s^2, sensor frame) of the thigh and (optional) trunk sensors, same samples.
    rate_hz
        Sampling rate (Hz); acti-motus resamples to its 30 Hz.
    thigh_rotation, trunk_rotation
        The sensors' axes in acti-motus's convention (:func:`thigh_axes`, :func:`trunk_axes`).
    """
    if not available():
        raise ValidationError("acti-motus is not installed: pip install 'inertia[actimotus]'")
    from actimotus import Activities, Features

    if not (np.isfinite(rate_hz) and rate_hz > 0):
        raise ValidationError(f"rate_hz must be positive, got {rate_hz}")
    th, idx = _frame(thigh, thigh_rotation, rate_hz, "thigh")
    if th.shape[0] < 10 * rate_hz:
        raise ValidationError(f"acti-motus needs at least 10 s of data, got {th.shape[0] / rate_hz:.1f} s")
    if np.isnan(th.to_numpy()).any():
        raise ValidationError("thigh: acti-motus takes no NaN samples; fill or cut the gaps first")
    log = logging.getLogger("actimotus")
    handler, old = _Collect(), (log.level, log.propagate)
    log.addHandler(handler)
    log.setLevel(logging.WARNING)
    log.propagate = False  # the library never prints: its warnings come back as notes
    try:
        feats = Features(calibrate=False).compute(th)
        kw = {}
        if trunk is not None:
            if trunk_rotation is None:
                raise ValidationError("trunk given without trunk_rotation")
            tr, _ = _frame(trunk, trunk_rotation, rate_hz, "trunk")
            if tr.shape != th.shape:
                raise ValidationError(f"trunk has {tr.shape[0]} samples, thigh {th.shape[0]}")
            kw["trunk"] = Features(calibrate=False).compute(tr)
        act, _ = Activities().compute(feats, **kw)
    finally:
        log.removeHandler(handler)
        log.setLevel(old[0])
        log.propagate = old[1]
    epochs = [str(v) for v in act["activity"].astype(str)]
    sec = (act.index - idx[0]).total_seconds().to_numpy()
    t = np.arange(th.shape[0]) / rate_hz
    k = np.searchsorted(sec, np.round(t))
    hit = (k < sec.size) & (sec[np.minimum(k, sec.size - 1)] == np.round(t))
    cls = np.array([ACTI_MOTUS_CLASSES.get(e, "") for e in epochs] + [""], dtype="<U8")
    labels = np.where(hit, cls[np.minimum(k, sec.size)], "")
    return ActiMotusOutput(labels.astype("<U8"), epochs, handler.messages)
