"""``inertia posture``: arm posture recognition (thesis ch. 2) and fingerprinting on real WiFi data."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

HELP = "Arm posture recognition (thesis ch. 2): RSS fingerprinting (kNN, p-kNN) on UJIIndoorLoc."

app = typer.Typer(help=HELP, no_args_is_help=True, add_completion=False, rich_markup_mode=None)


@app.callback()
def _group() -> None:
    """Arm posture recognition (thesis ch. 2)."""


@app.command()
def fingerprint(
    json_out: Annotated[Path, typer.Option("--json", help="Write the result JSON here (errors in m).")],
    dataset: Annotated[str, typer.Option("--dataset", help="Only ujiindoorloc.")] = "ujiindoorloc",
    home: Annotated[Path | None, typer.Option("--home", help="Data home (default: $INERTIA_DATA).")] = None,
    seed: Annotated[int, typer.Option("--seed", help="Seed of the cross-validation query subsample.")] = 0,
    quick: Annotated[bool, typer.Option("--quick", help="A small grid (smoke test; not the reported one).")] = False,
) -> None:
    """Train on UJIIndoorLoc's training file, test on its validation file; every choice by cross-validation on the
    training file (folds grouped by user and phone). Reads RSSI in dBm (100 in the files = not heard). Errors in
    EPSG:3857 metres (_m) and ground metres (_ground_m, divided by the projection's local scale); building and
    floor hit rates as fractions."""
    from inertia.cli.console import check_output, counted, say
    from inertia.core.atomic import write_text
    from inertia.core.errors import ValidationError
    from inertia.posture.protocols import FingerprintGrid, run_fingerprint_benchmark

    if dataset != "ujiindoorloc":
        raise ValidationError(f"--dataset {dataset!r}: only 'ujiindoorloc' holds fingerprints")
    check_output(json_out, "--json")
    grid = FingerprintGrid(metrics=("euclidean",), k=(1, 3), p_s=(1.0,), pknn_bin_db=(8.0,), pknn_k=(1,),
                           sklearn_k=(3,), n_query=100) if quick else FingerprintGrid()
    with counted("cross-validation on the training file") as bar:
        res = run_fingerprint_benchmark(home, grid=grid, seed=seed, progress=lambda _s, d, n: bar(d, n))
    write_text(json_out, res.to_json())
    for name in ("knn", "pknn", "sklearn_knn"):
        s = getattr(res, name)
        say(f"{name}: mean {s.mean_error_m:.2f} m (EPSG:3857), {s.mean_error_ground_m:.2f} m ground, median "
            f"{s.median_error_m:.2f} m, building {s.building_hit_rate:.3f}, floor {s.floor_hit_rate:.3f}; {s.params}")
    say(f"our kNN vs scikit-learn on identical settings: max difference {res.sklearn_equal_max_diff_m:.3g} m; "
        f"JSON -> {json_out}")
