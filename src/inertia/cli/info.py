"""``inertia info FILE``."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from rich.markup import escape
from rich.table import Table

import inertia.body  # noqa: F401  (registers the BVH reader)
from inertia.cli.console import console
from inertia.io.open import describe_file


def run(file: Path, *, json_out: bool) -> None:
    info = describe_file(file)
    if json_out:
        console.print_json(json.dumps(info))
        return
    head = f"[bold]{escape(str(file))}[/] ({info['format']})"
    if "summary" in info:
        console.print(head)
        console.print_json(json.dumps(info["summary"]))
        return
    for name, d in info["streams"].items():
        console.print(f"{head} {escape('[' + name + ']')}: {escape(_headline(d))}")
        if d["channels"]:
            table = Table("channel", "kind", "unit", "frame", "shape", "NaN samples")
            for cn, c in d["channels"].items():
                table.add_row(cn, c["kind"], c["unit"], c["frame"], "x".join(map(str, c["shape"])),
                              str(c["nan_samples"]))
            console.print(table)
        for track, t in d["tracks"].items():
            labels = ", ".join(t["labels"][:20]) + (" ..." if len(t["labels"]) > 20 else "")
            console.print(f"  track [bold]{escape(track)}[/]: {t['intervals']} intervals, labels: {escape(labels)}")
        for quirk in d["metadata"].get("quirks", [])[:10]:
            console.print(f"  note: {escape(str(quirk))}")


def _rate_text(d: dict[str, Any]) -> str:
    """The rate of a stream summary: regular, irregular (with the mean rate when there is one) or none."""
    if d["rate_hz"]:
        return f"{d['rate_hz']:g} Hz"
    nominal = d.get("nominal_rate_hz")
    return f"irregular (~{nominal:.4g} Hz)" if nominal else "irregular (no rate)"


def _headline(d: dict[str, Any]) -> str:
    """One line for any stream kind: counts (samples, channels, markers), rate, duration, sensors."""
    kind = d.get("kind", "")
    parts = [f"{'marker' if kind == 'markers' else kind} stream".lstrip(), f"{d['samples']} samples"]
    parts.append(f"{d.get('n_channels', len(d['channels']))} channels")
    if "n_markers" in d:
        parts.append(f"{d['n_markers']} markers")
    parts += [_rate_text(d), f"{d['duration_s']:.3f} s"]
    if d["sensors"]:
        parts.append(f"sensors: {', '.join(d['sensors'])}")
    return ", ".join(parts)
