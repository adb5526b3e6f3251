"""The clinician's report: one self-contained HTML page (figures embedded as base64 PNG, styles inline, no script,
no external URL) with the issues found in the input, the UPDRS estimate per leg with the rule that fired and every
rule's verdict, the variables table, the per-repetition table and the figures of ch. 4."""

from __future__ import annotations

import base64
import html
import io
from os import PathLike
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.figure import Figure

from inertia.core.atomic import write_text
from inertia.legagility.pipeline import LegKinematics
from inertia.legagility.plots import plot_amplitude_speed, plot_kinematics, plot_omega_overlay, plot_rhythm
from inertia.legagility.results import LegResult, SessionResult

__all__ = ["report_html", "write_report"]

_CSS = ("body{font-family:sans-serif;margin:2em;max-width:70em}table{border-collapse:collapse;margin:.5em 0}"
        "td,th{border:1px solid #bbb;padding:2px 6px;text-align:right}th{background:#eee}"
        ".issue{color:#a00}img{max-width:100%;display:block;margin:.5em 0}")


def _png(fig: Figure) -> str:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=80)
    return ("<img alt='figure' src='data:image/png;base64,"
            + base64.b64encode(buf.getvalue()).decode("ascii") + "'>")


def _fmt(v: Any) -> str:
    if isinstance(v, float):
        return "-" if not np.isfinite(v) else f"{v:.3g}" if abs(v) < 1000 else f"{v:.0f}"
    return html.escape(str(v))


def _leg(side: str, leg: LegResult | None, kin: LegKinematics | None) -> str:
    if leg is None:
        return f"<h2>{side} leg</h2><p class='issue'>missing</p>"
    out = [f"<h2>{side} leg ({html.escape(leg.sensor)})</h2>"]
    out += [f"<p class='issue'>{html.escape(i)}</p>" for i in leg.issues]
    if leg.updrs is not None:
        out.append(f"<p><b>UPDRS estimate: {leg.updrs.score}</b> ({html.escape(leg.updrs.rule)})</p><table>"
                   "<tr><th>rule</th><th>score</th><th>why</th></tr>"
                   + "".join(f"<tr><td>{html.escape(k)}</td><td>{v['score']}</td><td>{html.escape(v['why'])}</td></tr>"
                             for k, v in leg.updrs.reasons.items()) + "</table>")
    out.append("<table>" + "".join(f"<tr><th>{html.escape(k)}</th><td>{_fmt(v)}</td></tr>"
                                   for k, v in leg.variables.items()) + "</table>")
    if leg.repetitions:
        keys = list(leg.repetitions[0].to_dict())
        out.append("<table><tr><th>r</th>" + "".join(f"<th>{k}</th>" for k in keys) + "</tr>"
                   + "".join(f"<tr><td>{i + 1}</td>" + "".join(f"<td>{_fmt(v)}</td>" for v in r.to_dict().values())
                             + "</tr>" for i, r in enumerate(leg.repetitions)) + "</table>")
    if kin is not None:
        out.append(_png(plot_kinematics(leg, kin)))
        if leg.repetitions:
            out.append(_png(plot_omega_overlay(leg, kin)))
    return "\n".join(out)


def report_html(session: SessionResult, kinematics: dict[str, LegKinematics] | None = None, *,
                title: str = "Leg agility (UPDRS 3.8)") -> str:
    """The report as one HTML string (``kinematics``: per side, for the θ/ω figures)."""
    kins = kinematics if kinematics is not None else getattr(session, "_kinematics", {})
    parts = [f"<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'><title>{html.escape(title)}</title>"
             f"<style>{_CSS}</style></head><body><h1>{html.escape(title)}</h1>"]
    parts += [f"<p class='issue'>{html.escape(i)}</p>" for i in session.issues]
    d = session.right_left_difference_pct
    if d:
        parts.append("<h2>Right versus left (%)</h2><table>" + "".join(
            f"<tr><th>{k}</th><td>{_fmt(d[k])}</td></tr>" for k in ("Theta", "Omega", "D") if k in d) + "</table>")
    if any(getattr(session, s) is not None and getattr(session, s).repetitions for s in ("left", "right")):
        parts.append(_png(plot_amplitude_speed(session)) + _png(plot_rhythm(session)))
    for side in ("left", "right"):
        parts.append(_leg(side, getattr(session, side), kins.get(side)))
    parts.append("</body></html>")
    return "\n".join(parts)


def write_report(path: str | PathLike[str], session: SessionResult,
                 kinematics: dict[str, LegKinematics] | None = None) -> Path:
    """Write :func:`report_html` atomically to ``path``."""
    return write_text(path, report_html(session, kinematics))
