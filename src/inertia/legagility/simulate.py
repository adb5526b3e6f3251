"""Simulated leg-agility sessions with ground truth (thesis ch. 4.2-4.3; Table 4.2's two subjects and one preset
per UPDRS score of Table 4.1).

A session is what the thesis records: the left thigh's sensor during the left-leg exercise and the right thigh's
during the right-leg exercise, as two recordings. For each, :mod:`inertia.legagility.trajectory` gives the hip
flexion, the body model's skeleton (:func:`inertia.body.motion.example_motion`'s 15 segments) is posed seated
(pelvis 0.55 m above the floor, thighs horizontal forward, shanks vertical, the moving thigh raised by θ about
the lateral axis with its shank kept vertical, so the heel rises with the knee), and
:func:`inertia.sensors.virtual_imu` renders
the thigh sensor at the Movella DOT's rate with a consumer error model and a mounting misalignment: the sensor sits
on the thigh in one of the 24 axis-aligned orientations (which axis lies along the femur, and its sign, drawn from
the seed) turned by a further random rotation of ``misalignment_deg`` (std per axis).

Error model: ``"bmi270"`` by default (0.5 °/s turn-on gyroscope bias). The default MPU-9250 preset's 5 °/s turn-on
bias would shift ω by up to 5 °/s; :func:`inertia.legagility.pipeline.leg_kinematics` removes the gyroscope bias
measured on the seated rest, so both work, but the truth comparison of ω is cleaner on the BMI270.

The heel marker is the foot segment's origin moved 5 cm back and 6 cm down in the foot frame (world m, Z up).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from inertia.body import kinematics as kin
from inertia.body.motion import Motion, example_motion
from inertia.core import rotations as rot
from inertia.core.errors import ValidationError
from inertia.core.results import ResultMixin
from inertia.core.stream import SensorStream
from inertia.legagility.trajectory import LegTask, LegTrajectory, leg_trajectory
from inertia.sensors.placement import Placement
from inertia.sensors.synthesize import virtual_imu

__all__ = ["DOT_RATE", "PRESETS", "SimulatedLeg", "SimulatedSession", "preset_tasks", "simulate_session"]

DOT_RATE = 1e6 / 16667
"""The Movella DOT's rate (Hz): its ``SampleTimeFine`` steps 16667 µs."""

_MOCAP_RATE = 200.0
_SEAT_M = 0.55
_Y = np.array([0.0, 1.0, 0.0])


def _u(rng: np.random.Generator, lo: float, hi: float) -> float:
    return float(rng.uniform(lo, hi))


def _base(rng: np.random.Generator, **kw: Any) -> LegTask:
    d: dict[str, Any] = {"amplitude_deg": _u(rng, 22, 30), "ascent_s": _u(rng, 0.28, 0.4), "pause_s": (0.0, 0.08)}
    d.update(kw)
    return LegTask(**d)


def _healthy(rng: np.random.Generator) -> tuple[LegTask, LegTask]:
    t = _base(rng, ascent_s=_u(rng, 0.26, 0.32), pause_s=(0.0, 0.0))
    return t, t.scaled(_u(rng, 0.96, 1.04))


def _pd_updrs1(rng: np.random.Generator) -> tuple[LegTask, LegTask]:
    t = _base(rng, amplitude_deg=_u(rng, 28, 34), ascent_s=_u(rng, 0.55, 0.65), pause_s=(0.1, 0.25), hesitations=1,
              slowing=1.22)
    return t, t.scaled(0.81)


def _one_leg(rng: np.random.Generator, score: int) -> LegTask:
    if score == 0:
        return _base(rng)
    if score == 4:
        return _base(rng, amplitude_deg=_u(rng, 4.5, 6.5), ascent_s=_u(rng, 0.5, 0.8), pause_s=(0.1, 0.4))
    options: dict[int, list[dict[str, Any]]] = {
        1: [{"hesitations": 1}, {"slowing": 1.22}, {"decrement_onset": int(rng.integers(8, 10))},
            {"interruptions": int(rng.integers(1, 3))}],
        2: [{"decrement_onset": int(rng.integers(4, 7))}, {"interruptions": int(rng.integers(3, 6))},
            {"slowing": 1.6, "hesitations": 1}],
        3: [{"decrement_onset": 2}, {"interruptions": int(rng.integers(6, 8))}, {"freezing": 1},
            {"slowing": 2.2, "hesitations": 2}],
    }
    kw = dict(options[score][int(rng.integers(len(options[score])))])
    if score >= 2:
        kw.setdefault("tremor_deg", _u(rng, 0.0, 0.3))
    return _base(rng, **kw)


def _score(score: int) -> Callable[[np.random.Generator], tuple[LegTask, LegTask]]:
    def make(rng: np.random.Generator) -> tuple[LegTask, LegTask]:
        left = _one_leg(rng, score)
        right = _one_leg(rng, score).scaled(_u(rng, 0.9, 1.1))
        return left, right
    return make


PRESETS: dict[str, Callable[[np.random.Generator], tuple[LegTask, LegTask]]] = {
    "healthy": _healthy, "pd-updrs1": _pd_updrs1, **{f"updrs{k}": _score(k) for k in range(5)}}
"""Session presets: ``healthy`` and ``pd-updrs1`` (Table 4.2's subjects A and B: continuous and regular; one
hesitation, slight slowing, 0.1-0.25 s pauses, right leg 19 % slower) and ``updrs0`` ... ``updrs4`` (each leg
drawn with events of its score's row of Table 4.1)."""


def preset_tasks(preset: str, seed: int | np.random.SeedSequence | None = None) -> tuple[LegTask, LegTask]:
    """The (left, right) :class:`LegTask` of ``preset`` drawn from ``seed``."""
    if preset not in PRESETS:
        raise ValidationError(f"unknown preset {preset!r}; choose from {', '.join(PRESETS)}")
    return PRESETS[preset](np.random.default_rng(seed))


def _random_mount(rng: np.random.Generator, misalignment_deg: float) -> NDArray[np.float64]:
    axes = np.eye(3)
    perm = rng.permutation(3)
    signs = rng.choice([-1.0, 1.0], 3)
    m = axes[perm] * signs[:, None]
    if np.linalg.det(m) < 0:
        m[2] *= -1
    q0 = rot.from_matrix(m)
    small = rot.from_rotvec(np.deg2rad(misalignment_deg) * rng.standard_normal(3))
    return rot.multiply(q0, small)


def seated_motion(theta: NDArray[np.float64], side: str, rate: float = _MOCAP_RATE) -> Motion:
    """The body model's skeleton seated, the ``side`` thigh raised by ``theta`` (rad, ``(n,)``) about the lateral
    axis (hip flexion), its shank kept vertical; the other leg at rest."""
    base = example_motion(2)
    skel = base.skeleton
    n = theta.size
    local = rot.identity((n, skel.n_segments))
    for s in ("left", "right"):
        i_t, i_s = skel.index(f"thigh_{s}"), skel.index(f"shank_{s}")
        lift = theta if s == side else np.zeros(n)
        local[:, i_t] = rot.from_axis_angle(_Y, -(np.pi / 2 + lift))  # thigh bone (-z) forward, then raised
        local[:, i_s] = rot.from_axis_angle(_Y, np.pi / 2 + lift)  # shank back to vertical
    glob = kin.local_to_global(skel, local)
    pos = kin.forward_kinematics(skel, glob, np.array([0.0, 0.0, _SEAT_M]))
    return Motion(skel, rate, glob, pos, np.arange(n) / rate, None, {"content": f"leg-agility-{side}"})


@dataclass
class SimulatedLeg(ResultMixin):
    """One leg's exercise: the thigh sensor's ``stream`` is kept out of the JSON (``imu`` holds its arrays);
    ``trajectory`` the true hip flexion and events; ``heel_time``/``heel_pos`` the heel marker (s, world m);
    ``mount`` the sensor-to-thigh rotation used."""

    side: str
    trajectory: LegTrajectory
    time: NDArray[np.float64]
    acc: NDArray[np.float64]
    gyr: NDArray[np.float64]
    heel_time: NDArray[np.float64]
    heel_pos: NDArray[np.float64]
    mount: NDArray[np.float64]
    theta_true: NDArray[np.float64] = field(default_factory=lambda: np.zeros(0))

    def stream(self, sensor: str | None = None) -> SensorStream:
        """The thigh IMU as a regular stream (``<sensor>.acc`` m/s², ``<sensor>.gyr`` rad/s, sensor frame)."""
        from inertia.core.stream import Channel

        name = sensor or f"thigh_{self.side}"
        return SensorStream(self.time, {f"{name}.acc": Channel(self.acc, "m/s^2", "sensor", kind="acc"),
                                        f"{name}.gyr": Channel(self.gyr, "rad/s", "sensor", kind="gyr")},
                            rate=DOT_RATE, metadata={"source": "inertia.legagility.simulate"})


@dataclass
class SimulatedSession(ResultMixin):
    """A simulated session: ``preset``, ``seed``, the two legs and the error model's name."""

    preset: str
    seed: int
    left: SimulatedLeg
    right: SimulatedLeg
    noise: str = "bmi270"


def _leg(side: str, task: LegTask, seed: np.random.SeedSequence, noise: str, misalignment_deg: float
         ) -> SimulatedLeg:
    s_traj, s_mount, s_imu = seed.spawn(3)
    traj = leg_trajectory(task, _MOCAP_RATE, s_traj)
    motion = seated_motion(traj.theta, side)
    mount = _random_mount(np.random.default_rng(s_mount), misalignment_deg)
    lateral = 0.07 if side == "left" else -0.07
    pl = Placement(f"thigh_{side}", f"thigh_{side}", offset=(0.0, lateral, -0.2), rotation=tuple(mount))
    imu = virtual_imu(motion, [pl], DOT_RATE, noise=noise, seed=int(s_imu.generate_state(1)[0]),
                      channels=("acc", "gyr"), truth=False)
    foot = motion.skeleton.index(f"foot_{side}")
    heel = motion.positions[:, foot] + rot.rotate(motion.orientations[:, foot], np.array([-0.05, 0.0, -0.06]))
    return SimulatedLeg(side, traj, np.asarray(imu.time), np.asarray(imu[f"thigh_{side}.acc"]),
                        np.asarray(imu[f"thigh_{side}.gyr"]), np.asarray(motion.time), heel, mount,
                        np.interp(imu.time, traj.time, traj.theta))


def simulate_session(preset: str = "healthy", seed: int = 0, *, noise: str = "bmi270",
                     misalignment_deg: float = 5.0) -> SimulatedSession:
    """Simulate a session of ``preset`` (see :data:`PRESETS`) from ``seed`` (one seed gives the whole session)."""
    if not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValidationError(f"seed must be a non-negative integer, got {seed!r}")
    ss = np.random.SeedSequence([int(seed), 17])
    s_task, s_left, s_right = ss.spawn(3)
    left_task, right_task = preset_tasks(preset, s_task)
    return SimulatedSession(preset, int(seed), _leg("left", left_task, s_left, noise, misalignment_deg),
                            _leg("right", right_task, s_right, noise, misalignment_deg), noise)
