"""A virtual 2.4 GHz body-area radio: RSS of anchor-target links from node positions (seeded).

RSS (dBm) of one link at time t, target at x_t, anchor at a:

    RSS = P_tx - PL(d) - S(blocked) + M(x_t) + F_t,     then quantised to 1 dB, lost below the sensitivity or
                                                          with probability ``packet_loss``

- **Path loss PL**, by link type. On-body links (anchor on the body): IEEE 802.15.6 channel model CM3 (body
  surface to body surface), 2.4 GHz hospital-room fit ``PL(d) = a log10(d / 1 mm) + b + N``, ``a = 6.6``,
  ``b = 36.1`` dB, ``σ_N = 3.8`` dB (K. Y. Yazdandoost, K. Sayrafian-Pour, "Channel model for body area network
  (BAN)", IEEE P802.15-08-0780-12, 2010). Body-to-room links: CM4 (body surface to external) as a log-distance
  model with free-space loss at 1 m (``20 log10(4π · 1 m / λ) = 40.2`` dB at 2.44 GHz) and exponent ``n = 2``
  (line of sight), plus body shadowing.
- **Body shadowing S**: ``shadow_db`` added when the straight line between the nodes crosses the torso (a vertical
  elliptic cylinder); CM4's orientation dependence comes from this term (10-20 dB behind the torso is the range
  the body-to-external measurements report).
- **Static multipath M(x)**: a Gaussian random field of the target position per link, squared-exponential
  covariance of length ``multipath_length_m`` and std ``multipath_db`` (random Fourier features), so that
  neighbouring positions have similar fingerprints and a fingerprint is repeatable; the CM3 term ``N`` is this
  field's variance for on-body links, i.e. ``multipath_db`` defaults to CM3's σ_N.
- **Temporal fading F_t**: per link AR(1), std ``fading_db``, correlation time ``fading_tau_s`` (people moving in
  the room).
- **802.15.4 receiver**: RSSI reported in integer dBm, clipped at ``saturation_dbm``; a packet below
  ``sensitivity_dbm`` is lost, others lost at random with ``packet_loss``; lost packets are NaN.

Free parameters (``shadow_db``, ``multipath_db``, ``multipath_length_m``, ``fading_db``, ``fading_tau_s``,
``packet_loss``) are what an application calibrates; the cited path-loss parameters are fixed.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from inertia.core.errors import ValidationError
from inertia.core.results import ResultMixin

__all__ = ["RadioLink", "RadioModel", "Torso", "cm3_path_loss", "cm4_path_loss", "link_rss", "multipath_field"]

_N_FEATURES = 64


@dataclass(frozen=True)
class RadioModel(ResultMixin):
    """Parameters of the virtual radio (dB, dBm, m, s); see the module docstring for the sources."""

    tx_power_dbm: float = 0.0
    cm3_a: float = 6.6
    cm3_b_db: float = 36.1
    cm4_pl1m_db: float = 40.2
    cm4_exponent: float = 2.0
    shadow_db: float = 15.0
    multipath_db: float = 3.8
    multipath_length_m: float = 0.15
    fading_db: float = 3.5
    fading_tau_s: float = 0.3
    packet_loss: float = 0.02
    sensitivity_dbm: float = -95.0
    saturation_dbm: float = 0.0

    def __post_init__(self) -> None:
        for name in ("shadow_db", "multipath_db", "fading_db"):
            if not (np.isfinite(getattr(self, name)) and getattr(self, name) >= 0):
                raise ValidationError(f"{name} must be >= 0 dB, got {getattr(self, name)!r}")
        for name in ("multipath_length_m", "fading_tau_s"):
            if not (np.isfinite(getattr(self, name)) and getattr(self, name) > 0):
                raise ValidationError(f"{name} must be > 0, got {getattr(self, name)!r}")
        if not (0 <= self.packet_loss < 1):
            raise ValidationError(f"packet_loss must be in [0, 1), got {self.packet_loss!r}")


@dataclass(frozen=True)
class Torso(ResultMixin):
    """The body-shadowing obstacle: a vertical elliptic cylinder (m, world Z up)."""

    center: tuple[float, float] = (0.0, 0.0)
    half_width_m: float = 0.16
    half_depth_m: float = 0.11
    z_min_m: float = -0.8
    z_max_m: float = 0.05


@dataclass(frozen=True)
class RadioLink(ResultMixin):
    """One anchor-target link: ``on_body`` selects CM3 (True) or CM4 + shadowing (False)."""

    anchor: str
    target: str
    anchor_position: tuple[float, float, float]
    on_body: bool


def cm3_path_loss(d_m: ArrayLike, model: RadioModel | None = None) -> NDArray[np.float64]:
    """IEEE 802.15.6 CM3 path loss (dB) at distance ``d_m`` (m): ``a log10(d / 1 mm) + b`` (no random term)."""
    m = model or RadioModel()
    return m.cm3_a * np.log10(np.maximum(np.asarray(d_m, dtype=np.float64), 1e-3) * 1e3) + m.cm3_b_db


def cm4_path_loss(d_m: ArrayLike, model: RadioModel | None = None) -> NDArray[np.float64]:
    """Body-to-room log-distance path loss (dB): ``PL(1 m) + 10 n log10(d / 1 m)``."""
    m = model or RadioModel()
    return m.cm4_pl1m_db + 10.0 * m.cm4_exponent * np.log10(np.maximum(np.asarray(d_m, dtype=np.float64), 1e-2))


def _blocked(a: NDArray[np.float64], b: NDArray[np.float64], torso: Torso, n_steps: int = 24) -> NDArray[np.bool_]:
    """``(n,)`` True where the segment a-b (``(n, 3)`` each) crosses the torso cylinder (end points excluded)."""
    s = np.linspace(0.04, 0.96, n_steps)
    p = a[:, None, :] + s[None, :, None] * (b - a)[:, None, :]
    ex = ((p[..., 0] - torso.center[0]) / torso.half_width_m) ** 2
    ey = ((p[..., 1] - torso.center[1]) / torso.half_depth_m) ** 2
    inside = (ex + ey < 1.0) & (p[..., 2] > torso.z_min_m) & (p[..., 2] < torso.z_max_m)
    return inside.any(axis=1)


def multipath_field(positions: ArrayLike, std_db: float, length_m: float,
                    rng: np.random.Generator) -> NDArray[np.float64]:
    """A static Gaussian random field (dB) at ``positions`` ``(n, 3)`` m: squared-exponential covariance
    ``σ² exp(-|x - x'|² / (2 ℓ²))`` by random Fourier features drawn from ``rng``."""
    x = np.asarray(positions, dtype=np.float64)
    w = rng.standard_normal((_N_FEATURES, 3)) / length_m
    phase = rng.uniform(0, 2 * np.pi, _N_FEATURES)
    return std_db * np.sqrt(2.0 / _N_FEATURES) * np.cos(x @ w.T + phase).sum(axis=1)


def link_rss(link: RadioLink, target_positions: ArrayLike, time: ArrayLike, model: RadioModel,
             field_rng: np.random.Generator, noise_rng: np.random.Generator, torso: Torso | None = None,
             ) -> NDArray[np.float64]:
    """RSS (dBm, integer values, NaN = lost packet) of one link at each packet time.

    Parameters
    ----------
    link : the link (anchor position m, world; on-body or room).
    target_positions : ``(n, 3)`` target positions at the packet times (m, world).
    time : ``(n,)`` packet times (s, increasing).
    model : the radio parameters.
    field_rng : draws the link's static multipath field: pass a generator seeded per *link and user* so that the
        training and the online sessions of one user share the same environment.
    noise_rng : draws fading and packet loss (per session).
    torso : the shadowing obstacle (None: no shadowing).
    """
    x = np.asarray(target_positions, dtype=np.float64)
    t = np.asarray(time, dtype=np.float64)
    if x.ndim != 2 or x.shape[1] != 3 or t.shape != (len(x),):
        raise ValidationError(f"target_positions must be (n, 3) m and time (n,) s, got {x.shape} and {t.shape}")
    a = np.broadcast_to(np.asarray(link.anchor_position, dtype=np.float64), x.shape)
    d = np.linalg.norm(x - a, axis=1)
    pl = cm3_path_loss(d, model) if link.on_body else cm4_path_loss(d, model)
    if torso is not None and not link.on_body:
        pl = pl + model.shadow_db * _blocked(x, a, torso)
    m = multipath_field(x, model.multipath_db, model.multipath_length_m, field_rng)
    f = np.zeros(len(t))
    if len(t):
        e = noise_rng.standard_normal(len(t))
        f[0] = model.fading_db * e[0]
        rho = np.exp(-np.diff(t) / model.fading_tau_s)
        for i in range(1, len(t)):
            f[i] = rho[i - 1] * f[i - 1] + model.fading_db * np.sqrt(1 - rho[i - 1] ** 2) * e[i]
    rss = np.minimum(np.round(model.tx_power_dbm - pl + m + f), model.saturation_dbm)
    lost = (rss < model.sensitivity_dbm) | (noise_rng.random(len(t)) < model.packet_loss)
    return np.where(lost, np.nan, rss)
