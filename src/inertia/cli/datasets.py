"""``inertia datasets list | fetch NAME | verify [NAME]``: thin wrappers over :mod:`inertia.datasets`.

These commands move and check files; they convert no sensor data (readers convert units and frames when a file is
read: ``inertia info FILE``).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer
from rich.console import Console
from rich.markup import escape
from rich.progress import (
    BarColumn,
    DownloadColumn,
    Progress,
    TaskID,
    TextColumn,
    TimeRemainingColumn,
    TransferSpeedColumn,
)
from rich.table import Table

from inertia.cli.console import count_bar

if TYPE_CHECKING:
    from inertia.datasets.verify import VerifyReport

app = typer.Typer(help="The data home ($INERTIA_DATA): list, fetch and verify the known datasets.",
                  no_args_is_help=True, add_completion=False, rich_markup_mode=None)

HomeOpt = Annotated[Path | None, typer.Option("--home", help="Data home (default: $INERTIA_DATA or ~/inertia_data).")]


def _consoles() -> tuple[Console, Console]:
    from inertia.cli.console import console, err_console

    return console, err_console


@app.command("list")
def list_cmd(home: HomeOpt = None,
             json_out: Annotated[bool, typer.Option("--json", help="Print the registry as JSON.")] = False) -> None:
    """Every known dataset: whether it is in the data home, where it came from, rate and license.

    Reads the registry and the data home's folders. Writes nothing; the rate is the dataset's nominal sampling
    rate in Hz as published (its files keep their own units until a reader converts them to SI).
    """
    from inertia.datasets import REGISTRY, data_home
    from inertia.datasets.verify import laid_out_from

    console, _ = _consoles()
    root = data_home(home)
    rows = []
    for name, spec in REGISTRY.items():
        path = root / name
        rows.append({**spec.to_dict(), "present": path.is_dir(),
                     "laid_out_from": laid_out_from(path) if path.is_dir() else None})
    if json_out:
        console.print_json(json.dumps({"home": str(root), "datasets": rows}))
        return
    table = Table(title=escape(f"data home {root}"))
    for col in ("dataset", "here", "from"):
        table.add_column(col, no_wrap=True)
    for col in ("rate", "license", "what"):
        table.add_column(col)
    for r in rows:
        src = r["laid_out_from"] or ""
        src = "shared copy" if src.startswith("shared") else ("fetched" if src.startswith("fetched") else "-")
        table.add_row(r["name"], "[green]yes[/]" if r["present"] else "[dim]no[/]", src, r["rate"],
                      escape(r["license"]), escape(r["title"]))
    console.print(table)


def _parse_urls(values: list[str] | None, name: str) -> dict[str, str] | list[str] | None:
    if not values:
        return None
    from inertia.datasets import get

    keys = {s.key for s in get(name).sources}
    keyed = {}
    for v in values:
        key, sep, rest = v.partition("=")
        if sep and key in keys and "/" not in key:
            keyed[key] = rest
    if keyed and len(keyed) == len(values):
        return keyed
    return list(values)


@app.command()
def fetch(
    name: Annotated[str, typer.Argument(help="Dataset name (see `inertia datasets list`).")],
    url: Annotated[list[str] | None, typer.Option(
        "--url", help="Archive URL or local path instead of the public original; repeat per archive, in order, "
                      "or as KEY=URL (qmt-fullbody: qmt=..., imt=...).")] = None,
    base_url: Annotated[str | None, typer.Option(
        "--base-url", help="Mirror serving each archive under its file name "
                           "(default $INERTIA_FETCH_BASE_URL).")] = None,
    home: HomeOpt = None,
    sha256: Annotated[str | None, typer.Option("--sha256", help="Expected sha256 of the archive.")] = None,
    size: Annotated[int | None, typer.Option("--size", help="Expected size of the archive in bytes.")] = None,
    retries: Annotated[int, typer.Option("--retries", help="Resume a dropped connection this often.")] = 2,
    keep_archive: Annotated[bool, typer.Option("--keep-archive", help="Keep the verified archive.")] = False,
    reference: Annotated[Path | None, typer.Option(
        "--reference", help="A MANIFEST.sha256 to check the extracted files against (default: the dataset's "
                            "current one in the home).")] = None,
    lenient: Annotated[bool, typer.Option(
        "--lenient", help="Lay out even if files differ from the current MANIFEST.sha256 (noted).")] = False,
    json_out: Annotated[bool, typer.Option("--json", help="Print the result as JSON.")] = False,
) -> None:
    """Download the public original of NAME into the data home (resumable, verified, atomic).

    Reads an archive (the public URL, --url, or --base-url). Writes the dataset's files as published, bytes
    unchanged (no unit or frame conversion), plus MANIFEST.sha256 and SOURCE.md; sizes are in bytes.
    """
    from inertia.datasets import FetchProgress
    from inertia.datasets import fetch as do_fetch

    console, err_console = _consoles()
    tasks: dict[tuple[str, str], TaskID] = {}
    with Progress(TextColumn("{task.description}"), BarColumn(), DownloadColumn(), TransferSpeedColumn(),
                  TimeRemainingColumn(), console=err_console, transient=False) as bar:

        def progress(p: FetchProgress) -> None:
            if p.phase == "done":
                return
            key = (p.source, p.phase)
            if key not in tasks:
                what = {"download": "download", "verify": "sha256", "extract": "extract"}[p.phase]
                label = escape(f"{name} [{p.source}] {what}")
                tasks[key] = bar.add_task(label, total=p.total, completed=p.resumed_from)
            bar.update(tasks[key], completed=p.done, total=p.total)

        result = do_fetch(name, home, url=_parse_urls(url, name), base_url=base_url, progress=progress,
                          sha256=sha256, size=size, retries=retries, keep_archive=keep_archive, strict=not lenient,
                          reference_manifest=reference)
    if json_out:
        console.print_json(result.to_json())
        return
    console.print(f"[bold green]{escape(name)}[/] laid out at {escape(str(result.path))}: {result.files} files, "
                  f"{result.bytes:,} bytes, variant {result.variant or 'unknown'}; {result.reference_checked} files "
                  "checked against the previous MANIFEST.sha256")
    for s in result.sources:
        first = "recorded as first download" if s["first_download"] else "matches the first download"
        resumed = f", resumed at byte {s['resumed_from']:,}" if s["resumed_from"] else ""
        console.print(f"  {escape(str(s['url']))}: {s['size']:,} bytes, sha256 {s['sha256']} ({first}{resumed})")
    for n in result.notes:
        console.print(f"  [yellow]note:[/] {escape(n)}")


@app.command()
def verify(
    name: Annotated[str | None, typer.Argument(help="One dataset (default: every known dataset).")] = None,
    home: HomeOpt = None,
    json_out: Annotated[bool, typer.Option("--json", help="Print the report as JSON.")] = False,
    no_checksums: Annotated[bool, typer.Option(
        "--no-checksums", help="Compare file lists and counts only; do not hash contents.")] = False,
) -> None:
    """Check datasets against MANIFEST.sha256 and the documented counts; say which variant each is.

    Reads the data home's files (sha256 of each, unless --no-checksums). Writes nothing; times are in s.
    """
    console, _ = _consoles()
    report = _verify_with_bar(name, home, checksums=not no_checksums)
    if json_out:
        console.print_json(report.to_json())
    else:
        table = Table(show_lines=True,
                      title=escape(f"data home {report.home}") + ("" if report.checksums else " (no checksums)"))
        for col in ("dataset", "status", "variant", "manifest"):
            table.add_column(col, no_wrap=True)
        table.add_column("counts", min_width=16)
        for r in report.datasets:
            if not r.present:
                table.add_row(r.name, "[dim]absent[/]", "-", "-", "-")
                continue
            m = r.manifest
            if m is None or m.status == "absent":
                man = "[yellow]none[/]"
            elif m.ok:
                man = f"[green]ok[/] {m.hashed if m.checksums else m.listed}"
            else:
                man = f"[red]{len(m.missing)} miss/{len(m.extra)} extra/{len(m.mismatched)} bad[/]"
            counts = "\n".join(f"{k} {v:,}" for k, v in r.counts.items())
            dat = ""
            if r.user_files:
                dat = f"\n.dat {sum(u.ok for u in r.user_files)}/{len(r.user_files)} ok"
            status = "[green]ok[/]" if r.ok else "[red]FAILED[/]"
            table.add_row(r.name, status, r.variant or "[red]none[/]", man, counts + dat)
        console.print(table)
        console.print(f"{sum(r.seconds for r in report.datasets):.1f} s")
        for r in report.datasets:
            for p in r.problems if (r.present or report.requested) else []:
                console.print(f"[red]{r.name}:[/] {escape(p)}")
            for n in r.notes:
                console.print(f"[yellow]{r.name}:[/] {escape(n)}")
    if not report.ok:
        raise typer.Exit(code=1)


def _verify_with_bar(name: str | None, home: Path | None, *, checksums: bool) -> VerifyReport:
    """:func:`inertia.datasets.verify`, one dataset at a time under a counted progress bar on stderr."""
    from inertia.datasets import REGISTRY, data_home, get
    from inertia.datasets.verify import VerifyReport, verify_dataset

    names = list(REGISTRY) if name is None else [get(name).name]
    reports = []
    with count_bar() as bar:
        task = bar.add_task("verify", total=len(names))
        for i, n in enumerate(names):
            bar.update(task, completed=i, description=escape(f"verify {n}"))
            reports.append(verify_dataset(n, home, checksums=checksums))
        bar.update(task, completed=len(names), description="verify")
    return VerifyReport(home=str(data_home(home)), checksums=checksums, datasets=reports,
                        requested=None if name is None else names)
