"""Result dataclasses of the leg-agility analysis (thesis ch. 4), JSON round trip through
:class:`inertia.core.results.ResultMixin`.

Field names follow the thesis's symbols (``t_S``, ``t_P``, ``t_E``, ``Theta_A``...) with a non-SI unit only as a
name suffix (``_deg``, ``_deg_s``): these are the keys of ``inertia legagility analyze --json`` and of a simulated
session's ``truth.json``, so that a session is scored against its truth key by key.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from inertia.core.results import ResultMixin

__all__ = ["LegResult", "Repetition", "SessionResult", "UpdrsEstimate"]


@dataclass
class Repetition(ResultMixin):
    """One repetition ``r`` of the task: times in s from the first sample of the file, angles in degrees.

    ``Theta_A_deg``, ``Theta_D_deg``, ``Theta_deg``: eqs. 4.5-4.7; ``D_s = t_E - t_S``; ``Omega_deg_s``: eq. 4.8;
    ``pause_s``: ``t_S(r+1) - t_E(r)`` (NaN for the last); ``peak_interval_s``: ``t_P(r+1) - t_P(r)`` (NaN for the
    last); ``hesitations``: stalls of ω inside the repetition (fig. 4.7's micro-hesitations)."""

    t_S: float
    t_P: float
    t_E: float
    Theta_A_deg: float = float("nan")
    Theta_D_deg: float = float("nan")
    Theta_deg: float = float("nan")
    D_s: float = float("nan")
    Omega_deg_s: float = float("nan")
    pause_s: float = float("nan")
    peak_interval_s: float = float("nan")
    hesitations: int = 0


@dataclass
class UpdrsEstimate(ResultMixin):
    """A UPDRS leg-agility score 0-4 with the rule of Table 4.1 that fired (``rule``) and every rule's verdict
    (``reasons``: rule name -> the score it gives and why)."""

    score: int
    rule: str
    reasons: dict[str, Any] = field(default_factory=dict)


@dataclass
class LegResult(ResultMixin):
    """One leg: its repetitions, the variables over the task and the UPDRS estimate.

    ``variables``: ``n_repetitions``, ``Theta_mean_deg``, ``Omega_mean_deg_s``, ``decrement_onset`` (1-based
    repetition where Θ falls below the decrement threshold for good, 0 for none), ``slowing_ratio`` (mean D of the
    last three over the first three), ``hesitations``, ``interruptions``, ``freezing``, ``pause_mean_s``,
    ``peak_interval_mean_s``, ``Theta_trend_deg_per_rep``, ``Omega_trend_deg_s_per_rep`` (least-squares slopes).
    ``issues``: what was detected as not normal about the input and what was assumed (bad input is reported here,
    never silently analysed)."""

    sensor: str
    repetitions: list[Repetition] = field(default_factory=list)
    variables: dict[str, float] = field(default_factory=dict)
    updrs: UpdrsEstimate | None = None
    issues: list[str] = field(default_factory=list)
    alignment: dict[str, Any] = field(default_factory=dict)


@dataclass
class SessionResult(ResultMixin):
    """A session: ``left`` and ``right`` legs (``None`` when a leg is missing, said in ``issues``) and the
    right-versus-left relative differences in % (figs. 4.4b, 4.5b): ``100 (X_R - X_L) / X_L`` of the per-leg means
    (``Theta``, ``Omega``, ``D``) and per repetition (``Theta_per_repetition``, ``Omega_per_repetition``)."""

    left: LegResult | None = None
    right: LegResult | None = None
    right_left_difference_pct: dict[str, Any] = field(default_factory=dict)
    issues: list[str] = field(default_factory=list)
    metadata: dict[str, Any] = field(default_factory=dict)
