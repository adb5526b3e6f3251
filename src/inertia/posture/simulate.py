"""The thesis's testbed as a simulated preset (thesis ch. 2.4.1): arm motions on the body model, virtual IMUs and
the virtual radio of :mod:`inertia.sensors.radio`.

- Body: a five-segment skeleton (torso, head, right upper arm, forearm, hand) in the thesis's frame (origin at the
  right shoulder, x to the user's right, y forward, z up); each arm segment's local x axis runs along the bone,
  distal. Postures are **joint angles** (heading and pitch of each arm segment); each user's arm lengths give
  the positions, so Table 2.1 is recovered for a 30 cm upper arm and 25 cm forearm with devices mid-segment.
- Targets T1 (mid upper arm) and T2 (mid forearm): accelerometer and gyroscope by
  :func:`inertia.sensors.virtual_imu` at 100 Hz (its default noise model), down-sampled to the packet rate by
  taking the sample nearest each packet (what a node sending its latest reading does).
- Anchors: A2, A3, A5 in the room, A1 (hat), A4, A6, A7 (t-shirt) on the body. Figure 2.4 (b) is a scheme
  without coordinates: the positions below are this preset's assumption.
- Sessions per user: training (each of P1-P5 held 30 s, with a slow postural sway of ~1°), online (the five
  postures replayed 5 s each: *static*; then the four transitional movements of fig. 2.5 twice at constant speed,
  2-4 s each: *dynamic*), with unevaluated repositioning between phases. Intervals on track ``"phase"`` name
  each phase (``P1``.. / ``M1``..``M8``, attrs ``kind``: training / static / dynamic / reposition).
- Streams at 30 packets/s: ``T<j>_A<i>.rss`` (dBm, NaN = lost packet), ``T<j>.acc`` (m/s², sensor frame),
  ``T<j>.gyr`` (rad/s), ``T<j>.pos`` (true device position, m); metadata carries :data:`SIMULATOR_VERSION`, the
  radio model, the user's arm lengths and the seed.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

from inertia.body import Motion, Skeleton, forward_kinematics
from inertia.core.errors import ValidationError
from inertia.core.results import ResultMixin
from inertia.core.stream import Channel, Interval, SensorStream
from inertia.sensors import Placement, virtual_imu
from inertia.sensors.radio import RadioLink, RadioModel, Torso, link_rss

__all__ = ["MOVEMENTS", "POSTURES", "SIMULATOR_VERSION", "ThesisPreset", "User", "simulate_user"]

SIMULATOR_VERSION = "posture-sim/1.1"
"""Written into every simulated session; bumped whenever the model or its calibration changes. 1.1: FROZEN after
the calibration of docs/posture.md (fading_db 3.5 dB, chosen on seed 2014 so that the thesis's protocol gives
Table 2.3's averages; nothing judged afterwards changed it)."""

# (heading, pitch) in degrees of the upper arm and the forearm: Table 2.1 for a 30 / 25 cm arm
POSTURES: dict[str, tuple[tuple[float, float], tuple[float, float]]] = {
    "P1": ((90.0, -90.0), (90.0, -90.0)),
    "P2": ((90.0, 90.0), (90.0, 90.0)),
    "P3": ((90.0, 0.0), (90.0, 0.0)),
    "P4": ((0.0, 0.0), (0.0, 0.0)),
    "P5": ((135.0, 0.0), (180.0, 0.0)),
}
MOVEMENTS: tuple[tuple[str, ...], ...] = (("P2", "P3", "P1"), ("P4", "P3", "P5"), ("P1", "P3"), ("P3", "P4"))
"""Fig. 2.5: (a) lower P2 -> P1 through P3, (b) horizontal P4 -> P5 through P3, (c) raise P1 -> P3, (d) P3 -> P4."""

VERTICAL = (1, 3)
"""Movements (1-based, per repetition) on a vertical plane; 2 and 4 are horizontal."""


@dataclass(frozen=True)
class User(ResultMixin):
    """A simulated user: arm segment lengths (m)."""

    name: str
    upper_arm_m: float
    forearm_m: float


@dataclass(frozen=True)
class ThesisPreset(ResultMixin):
    """The testbed of ch. 2.4.1 (anchor positions m in the shoulder frame; rates Hz; durations s)."""

    users: tuple[User, ...] = (User("U1", 0.30, 0.25), User("U2", 0.28, 0.24), User("U3", 0.33, 0.27),
                               User("U4", 0.31, 0.26), User("U5", 0.27, 0.23))
    anchors: dict[str, tuple[float, float, float]] = field(default_factory=lambda: {
        "A1": (-0.18, 0.0, 0.38), "A2": (-1.5, 1.8, 0.3), "A3": (1.2, 2.0, -0.2), "A4": (-0.08, 0.11, -0.10),
        "A5": (1.8, -0.5, 0.4), "A6": (-0.28, 0.11, -0.10), "A7": (-0.18, -0.11, -0.15)})
    on_body: tuple[str, ...] = ("A1", "A4", "A6", "A7")
    packet_rate_hz: float = 30.0
    imu_rate_hz: float = 100.0
    training_s: float = 30.0
    static_s: float = 5.0
    movement_s: tuple[float, float] = (2.0, 4.0)
    repetitions: int = 2
    reposition_s: float = 1.5
    hold_s: float = 0.5
    sway_deg: float = 1.0
    radio: RadioModel = field(default_factory=RadioModel)
    torso: Torso = field(default_factory=lambda: Torso(center=(-0.18, 0.0)))
    version: str = SIMULATOR_VERSION

    @property
    def targets(self) -> tuple[str, ...]:
        return ("T1", "T2")


def _skeleton(user: User) -> Skeleton:
    offsets = np.array([[0, 0, 0], [0, 0, 0.45], [0.18, 0, 0.22], [user.upper_arm_m, 0, 0], [user.forearm_m, 0, 0]])
    return Skeleton(names=("torso", "head", "upper_arm_r", "forearm_r", "hand_r"), parents=np.array([-1, 0, 0, 2, 3]),
                    offsets=offsets)


_TORSO_ORIGIN = np.array([-0.18, 0.0, -0.22])


def _profile(n: int, ramp: float = 0.15) -> NDArray[np.float64]:
    """0 -> 1 over n samples at constant speed with short velocity ramps (a trapezoid)."""
    if n <= 1:
        return np.ones(n)
    u = np.linspace(0, 1, n)
    v = np.minimum(1.0, np.minimum(u, 1 - u) / ramp + 1e-9)
    s = np.concatenate([[0.0], np.cumsum((v[1:] + v[:-1]) / 2)])
    return s / s[-1]


def _min_jerk(n: int) -> NDArray[np.float64]:
    u = np.linspace(0, 1, n)
    return 10 * u ** 3 - 15 * u ** 4 + 6 * u ** 5


def _path(waypoints: list[NDArray[np.float64]], s: NDArray[np.float64]) -> NDArray[np.float64]:
    """Angles ``(n, 2, 2)`` along waypoints ``(2, 2)`` each, progress ``s`` in [0, 1] proportional to the upper
    arm's angular path."""
    w = np.stack(waypoints)
    seg = np.abs(np.diff(w[:, 0], axis=0)).sum(axis=1)
    cum = np.concatenate([[0.0], np.cumsum(seg)]) / max(seg.sum(), 1e-9)
    out = np.empty((len(s), 2, 2))
    for i in range(2):
        for j in range(2):
            out[:, i, j] = np.interp(s, cum, w[:, i, j])
    return out


class _Timeline:
    def __init__(self, rate: float) -> None:
        self.rate = rate
        self.angles: list[NDArray[np.float64]] = []
        self.intervals: list[Interval] = []
        self.n = 0

    def add(self, angles: NDArray[np.float64], label: str, kind: str) -> None:
        t0 = self.n / self.rate
        self.angles.append(angles)
        self.n += len(angles)
        self.intervals.append(Interval(t0, (self.n - 1) / self.rate, label, track="phase", attrs={"kind": kind}))

    def last(self) -> NDArray[np.float64]:
        return self.angles[-1][-1]


def _posture(name: str) -> NDArray[np.float64]:
    return np.array(POSTURES[name], dtype=np.float64)


def _timeline(preset: ThesisPreset, phase: str, rng: np.random.Generator) -> _Timeline:
    r = preset.imu_rate_hz
    tl = _Timeline(r)
    sway_f = rng.uniform(0.05, 0.3, (3, 2, 2))
    sway_p = rng.uniform(0, 2 * np.pi, (3, 2, 2))

    def sway(n: int) -> NDArray[np.float64]:
        t = (tl.n + np.arange(n))[:, None, None, None] / r
        return preset.sway_deg / np.sqrt(3) * np.sin(2 * np.pi * sway_f * t + sway_p).sum(axis=1) * np.sqrt(2)

    def go_to(target: NDArray[np.float64]) -> None:
        start = tl.last() if tl.angles else target
        n = max(int(preset.reposition_s * r), 2)
        s = _min_jerk(n)
        tl.add(start + s[:, None, None] * (target - start), "reposition", "reposition")

    def hold(p: NDArray[np.float64], seconds: float, label: str, kind: str) -> None:
        n = max(round(seconds * r), 1)
        tl.add(p + sway(n), label, kind)

    if phase == "training":
        for name in POSTURES:
            go_to(_posture(name))
            hold(_posture(name), preset.training_s, name, "training")
        return tl
    for name in POSTURES:
        go_to(_posture(name))
        hold(_posture(name), preset.static_s, name, "static")
    m = 0
    for _ in range(preset.repetitions):
        for way in MOVEMENTS:
            m += 1
            pts = [_posture(w) for w in way]
            go_to(pts[0])
            hold(pts[0], preset.hold_s, "hold", "reposition")
            n = round(rng.uniform(*preset.movement_s) * r)
            tl.add(_path(pts, _profile(n)) + sway(n) * 0.5, f"M{m}", "dynamic")
            hold(pts[-1], preset.hold_s, "hold", "reposition")
    return tl


def _quat(heading_pitch_deg: NDArray[np.float64]) -> NDArray[np.float64]:
    """Segment-to-world quaternions ``[w, x, y, z]`` whose x axis has the given heading and pitch."""
    a = np.deg2rad(heading_pitch_deg)
    return Rotation.from_euler("ZY", np.column_stack([a[..., 0].ravel(), -a[..., 1].ravel()])).as_quat(
        scalar_first=True).reshape(*heading_pitch_deg.shape[:-1], 4)


def _motion(user: User, angles: NDArray[np.float64], rate: float) -> Motion:
    sk = _skeleton(user)
    n = len(angles)
    q = np.zeros((n, 5, 4))
    q[:, :2, 0] = 1.0
    seg = _quat(angles)
    q[:, 2], q[:, 3], q[:, 4] = seg[:, 0], seg[:, 1], seg[:, 1]
    pos = forward_kinematics(sk, q, origin=_TORSO_ORIGIN)
    return Motion(skeleton=sk, rate=rate, orientations=q, positions=pos)


def _session(preset: ThesisPreset, user: User, phase: str, seeds: dict[str, np.random.SeedSequence],
             session_seed: np.random.SeedSequence, seed: int) -> SensorStream:
    kids = session_seed.spawn(3)
    tl = _timeline(preset, phase, np.random.default_rng(kids[0]))
    motion = _motion(user, np.concatenate(tl.angles), preset.imu_rate_hz)
    pls = [Placement("T1", "upper_arm_r", offset=(user.upper_arm_m / 2, 0.0, 0.0)),
           Placement("T2", "forearm_r", offset=(user.forearm_m / 2, 0.0, 0.0))]
    imu = virtual_imu(motion, pls, preset.imu_rate_hz, seed=int(kids[1].generate_state(1)[0]),
                      channels=("acc", "gyr"))
    t_imu = imu.time
    n_pk = int(np.floor((t_imu[-1] - t_imu[0]) * preset.packet_rate_hz)) + 1
    t = t_imu[0] + np.arange(n_pk) / preset.packet_rate_hz
    near = np.clip(np.searchsorted(t_imu, t), 0, len(t_imu) - 1)
    prev = np.clip(near - 1, 0, None)
    near = np.where(np.abs(t_imu[prev] - t) < np.abs(t_imu[near] - t), prev, near)
    chans: dict[str, Channel] = {}
    noise = np.random.default_rng(kids[2])
    for tg in preset.targets:
        pos = imu[f"{tg}.pos"][near]
        chans[f"{tg}.acc"] = Channel(imu[f"{tg}.acc"][near], "m/s^2", "sensor", kind="acc")
        chans[f"{tg}.gyr"] = Channel(imu[f"{tg}.gyr"][near], "rad/s", "sensor", kind="gyr")
        chans[f"{tg}.pos"] = Channel(pos, "m", "world", kind="pos")
        for an, ap in preset.anchors.items():
            link = RadioLink(an, tg, ap, an in preset.on_body)
            rss = link_rss(link, pos, t, preset.radio, np.random.default_rng(seeds[f"{tg}_{an}"]), noise,
                           preset.torso)
            chans[f"{tg}_{an}.rss"] = Channel(rss, "dBm", "none", kind="rss")
    meta = {"format": "inertia.posture.simulate", "simulator_version": preset.version, "phase": phase,
            "user": user.to_dict(), "seed": seed, "radio": preset.radio.to_dict(),
            "anchors": {k: list(v) for k, v in preset.anchors.items()}, "on_body": list(preset.on_body),
            "sensor_distances_m": [user.upper_arm_m / 2, user.forearm_m / 2],
            "segment_lengths_m": [user.upper_arm_m, user.forearm_m]}
    ivs = [Interval(i.start, i.stop, i.label, track=i.track, attrs=i.attrs) for i in tl.intervals]
    return SensorStream(t, chans, rate=preset.packet_rate_hz, intervals=ivs, metadata=meta)


def simulate_user(preset: ThesisPreset, user_index: int, seed: int) -> tuple[SensorStream, SensorStream]:
    """The training and online sessions of ``preset.users[user_index]``, reproducible from ``seed``.

    The static multipath of each link is drawn once per (user, link), shared by the two sessions (the room and
    the body do not change between training and use); fading, packet loss, sway, movement durations and IMU
    noise are drawn per session.
    """
    if not 0 <= user_index < len(preset.users):
        raise ValidationError(f"user_index must be in [0, {len(preset.users)}), got {user_index}")
    root = np.random.SeedSequence([seed, user_index])
    env, s_train, s_online = root.spawn(3)
    links = [f"{t}_{a}" for t in preset.targets for a in preset.anchors]
    seeds = dict(zip(links, env.spawn(len(links)), strict=True))
    user = preset.users[user_index]
    return (_session(preset, user, "training", seeds, s_train, seed),
            _session(preset, user, "online", seeds, s_online, seed))


def session_facts(stream: SensorStream) -> dict[str, Any]:
    """The simulator facts of a session (version, user, lengths)."""
    return dict(stream.metadata)
