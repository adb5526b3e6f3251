"""The fuzz campaign (fuzz/): deterministic cases, and a supervisor that catches hangs, crashes and memory blow-ups.

The fake format below is this module's ``FUZZ_FORMATS``: the workers import it as a plugin. Its reader does what
the file says (``ok``, ``hang``, ``abort``, ``memory``, ``raw``, ``refuse``, ``quirk``, ``exit``).
"""

from __future__ import annotations

import json
import os
import sys
import time
import warnings
from pathlib import Path

import pytest
from fuzz.campaign import main as campaign_main
from fuzz.campaign import rerun
from fuzz.mutations import Case, case_by_id, cases
from fuzz.runner import Limits, Supervisor, summarise
from fuzz.seeds import SPECS, FormatSpec

from inertia.core.errors import FileFormatError, InertiaWarning

PLUGIN = "tests.test_fuzz_campaign"


def _fake_read(path: Path) -> dict[str, bytes]:
    if not path.is_file():
        raise FileFormatError(path, "not a regular file")
    what = path.read_bytes()
    if what == b"hang":
        time.sleep(60)
    elif what == b"abort":
        os.abort()
    elif what == b"exit":
        os._exit(3)
    elif what == b"memory":
        hoard = []
        for _ in range(300):  # touched pages, <= 500 MB/s (the parent polls every 20 ms): 3 GB if never stopped
            hoard.append(b"\x01" * (10 * 2**20))
            time.sleep(0.02)
        return {"n": bytes(len(hoard))}
    elif what == b"raw":
        raise KeyError("channels")
    elif what == b"quirk":
        warnings.warn(f"{path}: a tolerated quirk", InertiaWarning, stacklevel=2)
        return {"data": b"ok"}
    elif not what.startswith(b"ok"):
        raise FileFormatError(path, f"expected 'ok', found {what[:8]!r}")
    return {"data": what}


FUZZ_FORMATS = [FormatSpec("fake", "x.fake", lambda: {"x.fake": b"ok"}, _fake_read, text=True),
                FormatSpec("fake-abort", "x.fake", lambda: {"x.fake": b"abort"}, _fake_read)]


def _case(i: int, content: bytes, fmt: str = "fake") -> Case:
    return Case(f"{fmt}:{i:03d}", fmt, content.decode(), "x.fake", {"x.fake": content})


# generous: on a loaded machine the memory case must still cross 200 MB before the 6 s timeout
LIMITS = Limits(timeout_s=6.0, rss_limit_mb=200.0)


@pytest.fixture
def supervised(tmp_path):
    def run(contents: list[bytes], *, jobs: int = 1):
        todo = [_case(i, c) for i, c in enumerate(contents)]
        return Supervisor(tmp_path, LIMITS, jobs=jobs, plugins=[PLUGIN]).run(todo, {"fake": _case(0, b"ok")})

    return run


def test_supervisor_catches_hang_crash_memory_and_goes_on(supervised):
    contents = [b"ok", b"hang", b"ok", b"abort", b"ok", b"memory", b"exit", b"raw", b"refuse", b"quirk", b"ok-2"]
    t0 = time.monotonic()
    recs = supervised(contents, jobs=2)
    assert time.monotonic() - t0 < 60
    assert [r["outcome"] for r in recs] == ["read-identical", "hang", "read-identical", "crash", "read-identical",
                                            "memory", "crash", "raw-error", "refused", "read-quirk",
                                            "read-different"]
    hang, crash, mem, exit_, raw, refused, quirk = (recs[i] for i in (1, 3, 5, 6, 7, 8, 9))
    assert LIMITS.timeout_s <= hang["seconds"] < LIMITS.timeout_s + 3 and hang["exception"] == "no answer in 6 s"
    assert crash["exception"] == "worker exit -6"  # SIGABRT
    assert exit_["exception"] == "worker exit 3"
    # the kill is at RSS > 200 MB, the record rounds to 0.1 MB: 200.04 MB is recorded as 200.0
    assert mem["exception"].startswith("RSS ") and mem["peak_rss_mb"] >= 200
    assert raw["exception"] == "KeyError" and "channels" in raw["message"] and "test_fuzz_campaign" in raw["where"]
    assert refused["names_file"] and "expected 'ok'" in refused["message"]
    assert quirk["quirks"] and "a tolerated quirk" in quirk["quirks"][0]
    assert [r["id"] for r in recs] == [f"fake:{i:03d}" for i in range(len(contents))]


def test_summary_counts_and_lists_failures(supervised):
    recs = supervised([b"ok", b"abort", b"raw", b"refuse", b"zzz"])
    s = summarise(recs)
    f = s["formats"]["fake"]
    assert f["tried"] == 5 and f["refused_naming_file"] == 2
    assert f["outcomes"] == {"refused": 2, "read-identical": 1, "read-different": 0, "read-quirk": 0,
                             "raw-error": 1, "crash": 1, "hang": 0, "memory": 0}
    assert [r["id"] for r in s["failures"]] == ["fake:001", "fake:002"]


def test_cli_check_json_and_markdown(tmp_path, capsys):
    args = ["--seed", "3", "--cases-per-format", "4", "--plugin", PLUGIN, "--timeout", "3",
            "--json", str(tmp_path / "r.json"), "--markdown", str(tmp_path / "r.md"), "--check", "--jobs", "2"]
    assert campaign_main([*args, "--formats", "fake"]) == 0
    report = json.loads((tmp_path / "r.json").read_text())
    fake = report["summary"]["formats"]["fake"]
    n = fake["tried"]
    assert n == len(report["cases"]) >= 13  # every structured case, even with 4 asked for
    assert fake["outcomes"]["read-identical"] >= 1 and fake["outcomes"]["refused"] >= n - 4
    assert sum(fake["outcomes"][o] for o in ("raw-error", "crash", "hang", "memory")) == 0
    assert "| fake | " in (tmp_path / "r.md").read_text()
    # the seed of fake-abort aborts the worker: --check fails and the case is listed for reproduction
    assert campaign_main([*args, "--formats", "fake,fake-abort"]) == 1
    md = (tmp_path / "r.md").read_text()
    assert "- `fake-abort:000` seed: **crash** worker exit -6" in md
    assert "--seed 3 --case ID" in md


def test_cases_are_deterministic_and_structured():
    spec = SPECS["bvh"]
    a, b = cases(spec, 12, 30), cases(spec, 12, 30)
    assert [(c.id, c.mutation, c.files) for c in a] == [(c.id, c.mutation, c.files) for c in b]
    other = cases(spec, 13, 30)
    assert [c.files for c in other] != [c.files for c in a]
    seed = a[0].files[spec.main]
    by = {c.mutation: c for c in a}
    assert by["seed"].preserving and by["seed"].files[spec.main] == seed
    assert by["empty"].files[spec.main] == b""
    assert len(by["garbage"].files[spec.main]) == len(seed) and by["garbage"].files[spec.main] != seed
    assert by[f"truncate@{len(seed) - 1}"].files[spec.main] == seed[:-1]
    assert by["truncate@1"].files[spec.main] == seed[:1]
    assert b"Frames: 1000000000000" in by["bvh_huge_frames:1e12"].files[spec.main]
    assert by["bvh_deep:2000"].files[spec.main].count(b"JOINT") == 2000
    assert by["special:fifo"].special == "fifo" and by["special:zero"].special == "zero"
    assert len(a) == 30 and a[-1].mutation.startswith("random:")
    assert case_by_id(spec, 12, a[17].id).files == a[17].files
    # more cases asked: the first ones stay the same
    assert [c.files for c in cases(spec, 12, 40)[:30]] == [c.files for c in a]


@pytest.mark.parametrize("fmt", ["npz", "parquet", "xdf", "c3d", "dsads"])
def test_format_aware_mutations_change_what_they_say(fmt):
    import io
    import zipfile

    cs = {c.mutation: c.files[c.main] for c in cases(SPECS[fmt], 12, 0)}
    if fmt == "npz":
        with zipfile.ZipFile(io.BytesIO(cs["npz_bomb:2GiB zeros in ch0"])) as z:
            info = z.getinfo("ch0.npy")
            assert info.file_size > 2**31 and info.compress_size < 3 * 2**20
        assert cs["npy_renamed"].startswith(b"\x93NUMPY")
    elif fmt == "parquet":
        assert b"{oops" in cs["pq_bad_json:{oops"]
    elif fmt == "xdf":
        assert b"<channel_count>1000000000</channel_count>" in cs["xdf_huge_channels:1e9"]
    elif fmt == "c3d":
        assert cs["c3d_huge_counts:points=65535"][2:4] == b"\xff\xff"
    else:
        assert b"inf" in cs["nonfinite:inf"] and cs["crlf"].count(b"\r\n") == 125


def test_real_seeds_read_identical_and_empty_refused_naming_the_file(tmp_path):
    fmts = ["bvh", "npz", "parquet", "xdf", "dsads", "tabular-csv"]
    todo, seeds = [], {}
    for f in fmts:
        cs = cases(SPECS[f], 12, 0)
        seeds[f] = cs[0]
        todo += [cs[0], next(c for c in cs if c.mutation == "empty")]
    recs = Supervisor(tmp_path, jobs=1).run(todo, seeds)
    assert [r["outcome"] for r in recs] == ["read-identical", "refused"] * len(fmts)
    assert all(r["names_file"] for r in recs[1::2])


def test_rerun_one_case_in_process(capsys):
    assert rerun("bvh:001", 12) == 0
    out = capsys.readouterr().out
    assert "case bvh:001: empty" in out and '"outcome": "refused"' in out and "empty file" in out


if __name__ == "__main__":  # pragma: no cover
    sys.exit(pytest.main([__file__, "-q"]))
