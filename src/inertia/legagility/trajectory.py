"""Kinematic model of one leg's leg-agility exercise (thesis ch. 4.1.2): the thigh's hip-flexion angle over ten
repetitions, with the variables of Table 4.1 as controls and their true events as output.

Each repetition rises from the seated rest (θ = 0) to its amplitude and comes back, each half a half-cosine
(velocity ``∝ sin``, zero at both ends). Controls (:class:`LegTask`): amplitude and ascent time, per-repetition
jitter, a decrement from a chosen repetition on (Table 4.1's "amplitude decrements"), a progressive slowing
(ratio of the last repetition's duration to the first's), hesitations (a stall of ``hesitation_s`` on the way up,
ω back to zero, part of the same repetition), pauses between repetitions, interruptions (pauses of 0.8-1.4 s),
freezing episodes (stops of 2.5-3.5 s with trembling), and a rest tremor added to the whole angle. The true
events ``t_S``, ``t_P``, ``t_E`` are those of the voluntary movement (the tremor is not part of it).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
from numpy.typing import NDArray

from inertia.core.errors import ValidationError
from inertia.core.results import ResultMixin

__all__ = ["LegTask", "LegTrajectory", "leg_trajectory"]

_DEG = np.pi / 180.0


@dataclass(frozen=True)
class LegTask(ResultMixin):
    """Controls of one leg's exercise (angles in degrees as the thesis reports them, times in s).

    ``decrement_onset``: 1-based repetition from which the amplitude falls (0: none), reaching
    ``decrement_final`` times the amplitude at the last repetition; ``slowing``: the last repetition's duration over
    the first's (1: none), growing linearly; ``hesitations``/``interruptions``/``freezing``: counts, placed on
    distinct repetitions drawn from the seed."""

    n_repetitions: int = 10
    amplitude_deg: float = 25.0
    ascent_s: float = 0.3
    descent_ratio: float = 0.85
    pause_s: tuple[float, float] = (0.0, 0.0)
    amplitude_jitter: float = 0.03
    duration_jitter: float = 0.04
    decrement_onset: int = 0
    decrement_final: float = 0.5
    slowing: float = 1.0
    hesitations: int = 0
    hesitation_s: tuple[float, float] = (0.12, 0.2)
    interruptions: int = 0
    freezing: int = 0
    tremor_deg: float = 0.0
    tremor_hz: float = 5.0
    rest_start_s: float = 3.0
    rest_end_s: float = 2.0

    def scaled(self, speed: float) -> LegTask:
        """The same task ``speed`` times as fast (``speed`` 0.81: 19 % slower, the thesis's subject B right leg)."""
        return replace(self, ascent_s=self.ascent_s / speed)


@dataclass
class LegTrajectory(ResultMixin):
    """The model's output: ``time`` (s, ``(n,)``), ``theta`` (rad, voluntary + tremor), the true events
    (``t_S``, ``t_P``, ``t_E``, s) and amplitudes (``amplitude_deg``) per repetition, and the placed events
    (``hesitation_reps``, ``interruption_after``, ``freezing_after``: 1-based repetition numbers); ``voluntary``: θ
    without the tremor (rad)."""

    time: NDArray[np.float64]
    theta: NDArray[np.float64]
    t_S: list[float] = field(default_factory=list)
    t_P: list[float] = field(default_factory=list)
    t_E: list[float] = field(default_factory=list)
    amplitude_deg: list[float] = field(default_factory=list)
    hesitation_reps: list[int] = field(default_factory=list)
    interruption_after: list[int] = field(default_factory=list)
    freezing_after: list[int] = field(default_factory=list)
    task: dict[str, Any] = field(default_factory=dict)
    voluntary: NDArray[np.float64] | None = None


def _half_cosine(a: float, b: float, n: int) -> NDArray[np.float64]:
    u = np.arange(n) / n
    return a + (b - a) * (1.0 - np.cos(np.pi * u)) / 2.0


def _check(task: LegTask) -> None:
    if task.n_repetitions < 1:
        raise ValidationError(f"n_repetitions must be >= 1, got {task.n_repetitions}")
    if not (task.amplitude_deg > 0 and task.ascent_s > 0 and task.descent_ratio > 0):
        raise ValidationError("amplitude_deg, ascent_s and descent_ratio must be > 0")
    if not 0 <= task.decrement_onset <= task.n_repetitions:
        raise ValidationError(f"decrement_onset must be 0 (none) or a repetition 1..{task.n_repetitions}")
    n_pause_events = task.interruptions + task.freezing
    if n_pause_events > task.n_repetitions - 1 or task.hesitations > task.n_repetitions:
        raise ValidationError("more interruptions/freezing episodes (between repetitions) or hesitations than "
                              "repetitions to place them on")


def _amplitudes(task: LegTask, rng: np.random.Generator) -> NDArray[np.float64]:
    n = task.n_repetitions
    amp = np.full(n, task.amplitude_deg) * (1.0 + task.amplitude_jitter * rng.uniform(-1, 1, n))
    if task.decrement_onset:
        k = task.decrement_onset - 1
        steps = n - k
        # at the onset the amplitude is already 0.7 of its start, then falls linearly to decrement_final
        frac = np.linspace(min(0.7, task.decrement_final + 0.2), task.decrement_final, max(steps, 1))
        amp[k:] *= frac[:steps]
    return amp


def leg_trajectory(task: LegTask, rate: float = 200.0, seed: int | np.random.SeedSequence | None = None
                   ) -> LegTrajectory:
    """Sample the model at ``rate`` Hz (s, rad); ``seed`` draws the jitter, the pauses and where events fall."""
    _check(task)
    rng = np.random.default_rng(seed)
    n = task.n_repetitions
    amp = _amplitudes(task, rng)
    slow = 1.0 + (task.slowing - 1.0) * (np.arange(n) / max(n - 1, 1))
    ascent = task.ascent_s * slow * (1.0 + task.duration_jitter * rng.uniform(-1, 1, n))
    descent = ascent * task.descent_ratio * (1.0 + task.duration_jitter * rng.uniform(-1, 1, n))
    pauses = rng.uniform(*task.pause_s, n - 1) if n > 1 else np.zeros(0)
    between = rng.permutation(np.arange(1, n))[: task.interruptions + task.freezing]  # after repetition k (1-based)
    inter, freeze = sorted(int(k) for k in between[: task.interruptions]), sorted(int(k) for k in
                                                                                  between[task.interruptions:])
    for k in inter:
        pauses[k - 1] = rng.uniform(0.8, 1.4)
    for k in freeze:
        pauses[k - 1] = rng.uniform(2.5, 3.5)
    hes = sorted(int(k) for k in rng.permutation(np.arange(2, n + 1) if n > 1 else np.arange(1, 2))[: task.hesitations])
    dt = 1.0 / rate
    pieces: list[NDArray[np.float64]] = [np.zeros(round(task.rest_start_s * rate))]
    t_s, t_p, t_e = [], [], []
    t_now = pieces[0].size * dt
    for r in range(n):
        a = amp[r] * _DEG
        t_s.append(t_now)
        if r + 1 in hes:
            h = rng.uniform(0.35, 0.65)
            n1 = max(2, round(ascent[r] * h * rate))
            n2 = max(2, round(ascent[r] * (1 - h) * rate))
            nh = max(1, round(rng.uniform(*task.hesitation_s) * rate))
            up = np.concatenate([_half_cosine(0.0, h * a, n1), np.full(nh, h * a), _half_cosine(h * a, a, n2)])
        else:
            up = _half_cosine(0.0, a, max(2, round(ascent[r] * rate)))
        down = _half_cosine(a, 0.0, max(2, round(descent[r] * rate)))
        pieces += [up, down]
        t_p.append(t_now + up.size * dt)
        t_now += (up.size + down.size) * dt
        t_e.append(t_now)
        if r < n - 1:
            npause = round(pauses[r] * rate)
            rest = np.zeros(npause)
            if r + 1 in freeze:  # trembling in place while frozen
                tt = np.arange(npause) * dt
                rest = 0.4 * _DEG * np.sin(2 * np.pi * 6.0 * tt) * np.sin(np.pi * tt / max(tt[-1], dt)) ** 2
            pieces.append(rest)
            t_now += npause * dt
    pieces.append(np.zeros(round(task.rest_end_s * rate)))
    theta = np.concatenate(pieces)
    time = np.arange(theta.size) * dt
    voluntary = theta.copy()
    if task.tremor_deg > 0:
        theta = theta + task.tremor_deg * _DEG * np.sin(2 * np.pi * task.tremor_hz * time + rng.uniform(0, 2 * np.pi))
    return LegTrajectory(time=time, theta=theta, t_S=t_s, t_P=t_p, t_E=t_e, amplitude_deg=[float(x) for x in amp],
                         hesitation_reps=hes, interruption_after=inter, freezing_after=freeze, task=task.to_dict(),
                         voluntary=voluntary)
