"""The fuzz campaign over every reader and both stream formats (issue 12).

    python fuzz/campaign.py --seed 12 --cases-per-format 40 --json out.json --markdown out.md [--formats bvh,npz]
                            [--check] [--jobs 2]
    python fuzz/campaign.py --seed 12 --case bvh:017      # rerun one case in this process, with its traceback

Seeds are built by :mod:`fuzz.seeds`, corrupted by :mod:`fuzz.mutations` and read in supervised workers
(:mod:`fuzz.runner`). ``--check`` exits 1 when any case ends in raw-error, crash, hang or memory.
"""

from __future__ import annotations

import argparse
import json
import shlex
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
if str(ROOT) not in sys.path:  # run as a script: make the fuzz package importable
    sys.path.insert(0, str(ROOT))

from fuzz.mutations import Case, case_by_id, cases  # noqa: E402
from fuzz.runner import FAILURES, OUTCOMES, Limits, Supervisor, summarise, write_case  # noqa: E402
from fuzz.seeds import SPECS  # noqa: E402
from fuzz.worker import classify, load_plugins  # noqa: E402


def build_cases(formats: list[str], seed: int, n: int) -> tuple[list[Case], dict[str, Case]]:
    """Every case of ``formats`` (``n`` at least per format) and the seed case of each."""
    out, seeds = [], {}
    for f in formats:
        cs = cases(SPECS[f], seed, n)
        seeds[f] = cs[0]
        out += cs
    return out, seeds


def markdown(report: dict[str, Any], max_listed: int = 60) -> str:
    """The report as a markdown table per format, then the failing and the suspect cases."""
    s = report["summary"]
    cols = ["refused", "read-identical", "read-different", "read-quirk", *FAILURES]
    lines = [f"Command: `{report['command']}` ({report['seconds']:.0f} s, seed {report['seed']}, limits "
             f"{report['limits']['timeout_s']:g} s and {report['limits']['rss_limit_mb']:g} MB per case)", "",
             "| format | tried | " + " | ".join(cols) + " | refusals naming the file | \"no reader recognises\" "
             "| suspect |", "|---|" + "---:|" * (len(cols) + 4)]
    for name, f in s["formats"].items():
        lines.append(f"| {name} | {f['tried']} | " + " | ".join(str(f["outcomes"][o]) for o in cols)
                     + f" | {f['refused_naming_file']} | {f['refused_unrecognised']} | {f['suspect']} |")
    t = s["totals"]
    lines.append(f"| **all** | {sum(t.values())} | " + " | ".join(f"**{t[o]}**" for o in cols) + " | | | |")
    lines += ["", f"### Failing cases ({len(s['failures'])}; rerun one with `python fuzz/campaign.py --seed "
              f"{report['seed']} --case ID`)", ""]
    for r in s["failures"][:max_listed]:
        where = f" ({r['where']})" if r.get("where") else ""
        msg = f": {r['message'][:160]}" if r.get("message") else ""
        lines.append(f"- `{r['id']}` {r['mutation']}: **{r['outcome']}** {r['exception']}{msg}{where}"
                     .replace("\n", " "))
    if len(s["failures"]) > max_listed:
        lines.append(f"- ... {len(s['failures']) - max_listed} more in the JSON")
    lines += ["", f"### Suspect cases ({len(s['suspects'])}: not failures, but look wrong)", ""]
    for r in s["suspects"][:max_listed]:
        lines.append(f"- `{r['id']}` {r['mutation']}: {r['outcome']}: {r['suspect']}"
                     + (f" ({r.get('exception')}: {r.get('message', '')[:100]})" if r.get("exception") else "")
                     .replace("\n", " "))
    if len(s["suspects"]) > max_listed:
        lines.append(f"- ... {len(s['suspects']) - max_listed} more in the JSON")
    return "\n".join(lines) + "\n"


def rerun(case_id: str, seed: int) -> int:
    """Run one case in this process; a raw error propagates with its traceback."""
    fmt = case_id.rsplit(":", 1)[0]
    case = case_by_id(SPECS[fmt], seed, case_id)
    with tempfile.TemporaryDirectory() as d:
        seed_case = case_by_id(SPECS[fmt], seed, f"{fmt}:000")
        seed_rec = classify(fmt, write_case(seed_case, Path(d) / "seed") / case.main, None)
        seed_info = (seed_rec["digest"], set(seed_rec["all_quirks"])) if "digest" in seed_rec else None
        path = write_case(case, Path(d) / "case") / case.main
        print(f"case {case.id}: {case.mutation} ({path.stat().st_size} bytes in {case.main})")
        rec = classify(fmt, path, seed_info)
        rec.pop("digest", None)
        print(json.dumps(rec, indent=1))
        if rec["outcome"] == "raw-error":
            SPECS[fmt].read(path)
    return 0


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seed", type=int, default=12)
    ap.add_argument("--cases-per-format", type=int, default=40,
                    help="cases per format (at least the structured ones: seed, empty, garbage, truncations, ...)")
    ap.add_argument("--formats", help="comma-separated subset of: " + ",".join(SPECS))
    ap.add_argument("--json", type=Path, help="write the full report (every case) here")
    ap.add_argument("--markdown", type=Path, help="write the table and the failing cases here")
    ap.add_argument("--check", action="store_true", help="exit 1 on any raw-error, crash, hang or memory")
    ap.add_argument("--jobs", type=int, default=2, help="workers run at once")
    ap.add_argument("--timeout", type=float, default=10.0, help="seconds per case before it counts as a hang")
    ap.add_argument("--rss-limit-mb", type=float, default=1024.0, help="worker memory that counts as memory")
    ap.add_argument("--plugin", action="append", default=[], help="module adding FUZZ_FORMATS (self-test)")
    ap.add_argument("--keep", type=Path, help="keep the case files in this folder")
    ap.add_argument("--case", help="rerun one case (e.g. bvh:017) in this process, with its traceback")
    args = ap.parse_args(argv)
    load_plugins(args.plugin)
    if args.case:
        return rerun(args.case, args.seed)
    formats = args.formats.split(",") if args.formats else list(SPECS)
    unknown = [f for f in formats if f not in SPECS]
    if unknown:
        ap.error(f"unknown formats {unknown}; known: {', '.join(SPECS)}")
    t0 = time.monotonic()
    todo, seeds = build_cases(formats, args.seed, args.cases_per_format)
    limits = Limits(args.timeout, args.rss_limit_mb)

    def progress(done: int, total: int) -> None:
        if done % 50 == 0 or done == total:
            print(f"fuzz: {done}/{total} cases, {time.monotonic() - t0:.0f} s", file=sys.stderr, flush=True)

    with tempfile.TemporaryDirectory(prefix="inertia-fuzz-") as tmp:
        workdir = args.keep or Path(tmp)
        records = Supervisor(workdir, limits, jobs=args.jobs, plugins=args.plugin, progress=progress).run(todo, seeds)
    cmd = "python fuzz/campaign.py " + shlex.join(argv if argv is not None else sys.argv[1:])
    report = {"command": cmd, "seed": args.seed, "cases_per_format": args.cases_per_format,
              "limits": {"timeout_s": limits.timeout_s, "rss_limit_mb": limits.rss_limit_mb},
              "seconds": round(time.monotonic() - t0, 1), "outcomes": list(OUTCOMES),
              "summary": summarise(records), "cases": records}
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(report, indent=1))
    md = markdown(report)
    if args.markdown:
        args.markdown.parent.mkdir(parents=True, exist_ok=True)
        args.markdown.write_text(md)
    print(md)
    failed = sum(report["summary"]["totals"][o] for o in FAILURES)
    if args.check and failed:
        print(f"fuzz: {failed} case(s) ended in {'/'.join(FAILURES)}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
