"""fetch(): download from a local HTTP server, resume, verify, map the layout, lay out atomically."""

from __future__ import annotations

import dataclasses
import importlib
import json
from pathlib import Path

import pytest
from filelock import FileLock

from inertia.core.errors import FetchError
from inertia.datasets.fetch import FETCH_RECORD, fetch, resolve_urls
from inertia.datasets.manifest import read_manifest, sha256_file, write_manifest
from inertia.datasets.registry import REGISTRY, get
from inertia.datasets.verify import verify
from tests.datasets import dsads_uci_zip, github_archive, sha256, tree_files, zip_bytes

DSADS_FILE = get("dsads").sources[0].filename
fetch_mod = importlib.import_module("inertia.datasets.fetch")  # the package exports the function as `fetch`




def _downloads(home: Path) -> list[str]:
    """What the downloads folder holds besides the lock files (which filelock keeps, unlocked, on purpose)."""
    return sorted(p.name for p in (home / ".inertia-downloads").iterdir() if not p.name.endswith(".lock"))


def _no_leftovers(home: Path, name: str) -> None:
    hidden = [p.name for p in home.iterdir() if p.name.startswith((".inertia-tmp", ".inertia-old"))]
    assert hidden == [], hidden


def test_full_download_lays_out_dsads(server, home):
    archive = dsads_uci_zip()
    server.files[DSADS_FILE] = archive
    seen = []
    res = fetch("dsads", home, base_url=server.base_url, progress=seen.append, chunk_size=200)
    root = home / "dsads"
    assert res.path == str(root)
    files = tree_files(root)
    expected = {f"data/a{a:02d}/p{p}/s{s:02d}.txt" for a in (1, 9) for p in (1, 2) for s in (1, 2)}
    assert expected <= set(files)
    assert "extra/notes.txt" not in files and not any(k.startswith("extra") for k in files)
    # MANIFEST of what was extracted (+ the generated SOURCE.md), every hash right
    manifest = read_manifest(root / "MANIFEST.sha256")
    assert set(manifest) == expected | {"SOURCE.md"}
    for rel, digest in manifest.items():
        assert sha256_file(root / rel) == digest
    assert (root / "MANIFEST.sha256").read_text().splitlines()[0].split("  ")[1].startswith("./")
    src = json.loads((root / ".inertia-source.json").read_text())
    assert src["sources"][0]["sha256"] == sha256(archive)
    # the sha256 of the first download is recorded in the home
    record = json.loads((home / FETCH_RECORD).read_text())
    (entry,) = record.values()
    assert entry["sha256"] == sha256(archive) and entry["size"] == len(archive)
    assert res.sources[0]["first_download"] is True and res.sources[0]["resumed_from"] == 0
    # progress: streamed download to the end, then verify, extract, done
    downloads = [p for p in seen if p.phase == "download"]
    assert len(downloads) > 3 and downloads[-1].done == downloads[-1].total == len(archive)
    assert [p.phase for p in seen][-1] == "done"
    assert {"verify", "extract"} <= {p.phase for p in seen}
    # no download or temporary folder left behind
    assert _downloads(home) == []
    _no_leftovers(home, "dsads")
    rep = verify("dsads", home)
    assert rep["dsads"].manifest.status == "ok" and rep["dsads"].laid_out_from.startswith("fetched")
    assert rep["dsads"].counts == {"files": 8, "activities": 2, "subjects": 2, "recordings": 4}


def test_interrupted_download_resumes_with_range(server, home):
    archive = dsads_uci_zip(activities=(1, 2, 3), segments=tuple(range(1, 11)))
    server.files[DSADS_FILE] = archive
    cut = len(archive) // 3
    server.fail_after[DSADS_FILE] = cut
    with pytest.raises(FetchError, match="interrupted.*resume"):
        fetch("dsads", home, base_url=server.base_url, retries=0)
    assert not (home / "dsads").exists()  # never a half dataset
    part = home / ".inertia-downloads" / (DSADS_FILE + ".part")
    assert part.stat().st_size == cut
    _no_leftovers(home, "dsads")

    res = fetch("dsads", home, base_url=server.base_url, retries=0)
    _name, headers = server.requests[-1]
    assert headers.get("Range") == f"bytes={cut}-" and headers.get("If-Range", "").startswith('"')
    assert res.sources[0]["resumed_from"] == cut
    assert res.sources[0]["sha256"] == sha256(archive)
    assert (home / "dsads" / "data" / "a03" / "p2" / "s10.txt").is_file()
    assert not part.exists()


def test_dropped_connection_is_resumed_within_one_call(server, home):
    archive = dsads_uci_zip()
    server.files[DSADS_FILE] = archive
    server.fail_after[DSADS_FILE] = 100
    res = fetch("dsads", home, base_url=server.base_url, retries=1)
    assert [h.get("Range") for _, h in server.requests] == [None, "bytes=100-"]
    assert res.sources[0]["sha256"] == sha256(archive)


def test_server_without_range_support_restarts(server, home):
    archive = dsads_uci_zip()
    server.files[DSADS_FILE] = archive
    server.fail_after[DSADS_FILE] = 200
    with pytest.raises(FetchError):
        fetch("dsads", home, base_url=server.base_url, retries=0)
    server.no_range = True
    res = fetch("dsads", home, base_url=server.base_url, retries=0)
    assert res.sources[0]["sha256"] == sha256(archive) and res.sources[0]["resumed_from"] == 0


def test_changed_remote_file_restarts_instead_of_mixing(server, home):
    old = dsads_uci_zip(activities=(1,))
    server.files[DSADS_FILE] = old
    server.fail_after[DSADS_FILE] = 150
    with pytest.raises(FetchError):
        fetch("dsads", home, base_url=server.base_url, retries=0)
    new = dsads_uci_zip(activities=(2,))
    server.files[DSADS_FILE] = new  # the ETag changes, so If-Range makes the server send the whole file
    res = fetch("dsads", home, base_url=server.base_url, retries=0)
    assert res.sources[0]["sha256"] == sha256(new)
    assert (home / "dsads" / "data" / "a02").is_dir() and not (home / "dsads" / "data" / "a01").exists()


def test_size_mismatch_raises_and_leaves_no_dataset(server, home):
    server.files[DSADS_FILE] = dsads_uci_zip()
    with pytest.raises(FetchError, match="expected 12345"):
        fetch("dsads", home, base_url=server.base_url, size=12345)
    assert not (home / "dsads").exists()
    assert not any((home / ".inertia-downloads").glob("*.part"))
    _no_leftovers(home, "dsads")


def test_sha_mismatch_raises_and_leaves_no_dataset(server, home):
    server.files[DSADS_FILE] = dsads_uci_zip()
    with pytest.raises(FetchError, match="sha256"):
        fetch("dsads", home, base_url=server.base_url, sha256="0" * 64)
    assert not (home / "dsads").exists()
    assert _downloads(home) == []
    assert not (home / FETCH_RECORD).exists()  # nothing recorded from a bad download


def test_later_download_checked_against_the_first(server, home):
    first = dsads_uci_zip()
    server.files[DSADS_FILE] = first
    fetch("dsads", home, base_url=server.base_url)
    before = tree_files(home / "dsads")
    server.files[DSADS_FILE] = dsads_uci_zip(activities=(5,))  # the "publisher" (or a mirror) changed it
    with pytest.raises(FetchError, match="differs from the first download"):
        fetch("dsads", home, base_url=server.base_url)
    assert tree_files(home / "dsads") == before  # the dataset is left as it was
    # the same archive again is accepted, and not re-recorded as a first download
    server.files[DSADS_FILE] = first
    res = fetch("dsads", home, base_url=server.base_url)
    assert res.sources[0]["first_download"] is False


def test_github_archive_top_folder_and_layout_mapping(server, home):
    spec = get("repoimu")
    src = spec.sources[0]
    archive = github_archive("RepoIMU", src.commit, {
        "README.md": "# RepoIMU\n",
        "TStick/TStick_Test01_Static.csv": "a;b;\n1;2\n",
        "TStick/TStick_Test02_Trial1.csv": "a;b;\n1;2\n",
        "Pendulum/Pendulum_Test01a_Static_Segment_1.csv": "a;b;\n1;2\n",
        "matlab/some_script.m": "% code, not data\n",
    })
    server.files[src.filename] = archive
    fetch("repoimu", home, base_url=server.base_url)
    files = set(tree_files(home / "repoimu"))
    assert files == {"README.md", "SOURCE.md", "MANIFEST.sha256", ".inertia-source.json",
                     "TStick/TStick_Test01_Static.csv", "TStick/TStick_Test02_Trial1.csv",
                     "Pendulum/Pendulum_Test01a_Static_Segment_1.csv"}
    assert "RepoIMU" in (home / "repoimu" / "SOURCE.md").read_text()


def test_github_archive_needs_one_top_folder(server, home):
    src = get("repoimu").sources[0]
    server.files[src.filename] = zip_bytes({"TStick/TStick_Test01_Static.csv": "x", "README.md": "y"})
    with pytest.raises(FetchError, match="top folder"):
        fetch("repoimu", home, base_url=server.base_url)
    assert not (home / "repoimu").exists()


def test_nested_zip_and_uci_inner_folder(server, home):
    inner = zip_bytes({"UJIndoorLoc/trainingData.csv": "WAP001,FLOOR\n100,1\n100,2\n",
                       "UJIndoorLoc/validationData.csv": "WAP001,FLOOR\n-80,0\n"})
    server.files[get("ujiindoorloc").sources[0].filename] = zip_bytes({"UJIndoorLoc.zip": inner})
    res = fetch("ujiindoorloc", home, base_url=server.base_url)
    assert (home / "ujiindoorloc" / "trainingData.csv").read_text().count("\n") == 3
    assert res.counts == {"training_rows": 2, "validation_rows": 1}


def test_two_archives_per_dataset_and_explicit_urls(server, home):
    spec = get("qmt-fullbody")
    qmt, imt = spec.sources
    server.files["a.zip"] = github_archive("qmt", qmt.commit, {
        "examples/full_body_example_data.mat": b"MATLAB 5.0 fake",
        "examples/full_body_example_data.mat.license": "MIT",
        "qmt/__init__.py": "code",
    })
    server.files["b.zip"] = github_archive("imt", imt.commit, {
        "examples/data/knee_tracking1/femur.csv": "x", "examples/data/knee_tracking1/tibia.csv": "y",
        "examples/data/data_lower_extremities_human.pickle": b"\x80",
    })
    with pytest.raises(FetchError, match="one URL per archive"):
        fetch("qmt-fullbody", home, url=server.url("a.zip"))
    res = fetch("qmt-fullbody", home, url={"qmt": server.url("a.zip"), "imt": server.url("b.zip")})
    files = set(tree_files(home / "qmt-fullbody"))
    assert {"full_body_example_data.mat", "full_body_example_data.mat.license", "imt-dot/knee_tracking1/femur.csv",
            "imt-dot/knee_tracking1/tibia.csv"} <= files
    assert not any(f.endswith(".pickle") or f.endswith(".py") for f in files)
    assert res.counts == {"mat_files": 1, "dot_csv_files": 2, "dot_recordings": 1}
    assert len(json.loads((home / FETCH_RECORD).read_text())) == 2


def test_url_overrides(monkeypatch, tmp_path):
    monkeypatch.delenv("INERTIA_FETCH_BASE_URL", raising=False)
    monkeypatch.delenv("INERTIA_FETCH_URL_DSADS", raising=False)
    assert resolve_urls("dsads") == {"uci": get("dsads").sources[0].url}
    assert resolve_urls("dsads")["uci"].startswith("https://archive.ics.uci.edu/static/public/256/")
    monkeypatch.setenv("INERTIA_FETCH_BASE_URL", "http://mirror.example/ds/")
    assert resolve_urls("dsads")["uci"] == "http://mirror.example/ds/daily%2Band%2Bsports%2Bactivities.zip"
    monkeypatch.setenv("INERTIA_FETCH_URL_DSADS", "http://other.example/x.zip")
    assert resolve_urls("dsads")["uci"] == "http://other.example/x.zip"
    assert resolve_urls("dsads", url="http://given.example/y.zip")["uci"] == "http://given.example/y.zip"
    assert resolve_urls("dsads", url=str(tmp_path / "z.zip"))["uci"].startswith("file://")
    monkeypatch.setenv("INERTIA_FETCH_URL_QMT_FULLBODY_IMT", "http://imt.example/i.zip")
    urls = resolve_urls("qmt-fullbody")
    assert urls["imt"] == "http://imt.example/i.zip" and urls["qmt"].startswith("http://mirror.example/ds/qmt-")
    with pytest.raises(FetchError):
        resolve_urls("qmt-fullbody", url=["a", "b", "c"])


def test_local_file_as_url(home, tmp_path):
    z = tmp_path / "dl.zip"
    z.write_bytes(dsads_uci_zip())
    fetch("dsads", home, url=str(z))
    assert (home / "dsads" / "data" / "a09" / "p2" / "s02.txt").is_file()


def test_unreachable_url_names_the_overrides(home):
    with pytest.raises(FetchError, match="INERTIA_FETCH_BASE_URL"):
        fetch("dsads", home, url="http://127.0.0.1:9/nothing.zip", retries=0, timeout=5)
    assert not (home / "dsads").exists()


def test_http_error_and_not_a_zip(server, home):
    with pytest.raises(FetchError, match="404"):
        fetch("dsads", home, base_url=server.base_url)
    server.files[DSADS_FILE] = b"<html>rate limited</html>"
    with pytest.raises(FetchError, match="not a zip"):
        fetch("dsads", home, base_url=server.base_url)
    assert not (home / "dsads").exists()
    assert _downloads(home) == []  # a bad archive is not kept for reuse


def test_wrong_archive_without_the_layout(server, home):
    server.files[DSADS_FILE] = zip_bytes({"README": "something else"})
    with pytest.raises(FetchError, match="no file of the archive"):
        fetch("dsads", home, base_url=server.base_url)


def test_git_lfs_pointers_are_refused(server, home):
    src = get("repoimu").sources[0]
    server.files[src.filename] = github_archive("RepoIMU", src.commit, {
        "TStick/TStick_Test01_Static.csv": "version https://git-lfs.github.com/spec/v1\noid sha256:ab\nsize 9\n",
        "Pendulum/Pendulum_Test01a_Static_Segment_1.csv": "1;2\n"})
    with pytest.raises(FetchError, match="Git LFS"):
        fetch("repoimu", home, base_url=server.base_url)


def test_refetch_is_checked_against_the_existing_manifest(server, home):
    root = home / "dsads"
    (root / "data" / "a01" / "p1").mkdir(parents=True)
    (root / "data" / "a01" / "p1" / "s01.txt").write_text("the shared copy's bytes\n")
    (root / "SOURCE.md").write_text("shared\n")
    write_manifest(root, {"data/a01/p1/s01.txt": sha256_file(root / "data/a01/p1/s01.txt"),
                          "SOURCE.md": sha256_file(root / "SOURCE.md")})
    before = tree_files(root)
    server.files[DSADS_FILE] = dsads_uci_zip()
    with pytest.raises(FetchError, match="differ from the dataset's MANIFEST"):
        fetch("dsads", home, base_url=server.base_url)
    assert tree_files(root) == before
    _no_leftovers(home, "dsads")
    res = fetch("dsads", home, base_url=server.base_url, strict=False)
    assert res.reference_checked == 1 and any("differ" in n for n in res.notes)
    assert "the shared copy" not in (root / "data" / "a01" / "p1" / "s01.txt").read_text()


def test_matching_manifest_is_replaced_atomically(server, home):
    archive = dsads_uci_zip()
    server.files[DSADS_FILE] = archive
    fetch("dsads", home, base_url=server.base_url)
    res = fetch("dsads", home, base_url=server.base_url)  # the existing manifest is now the reference
    assert res.reference_checked == 8  # every data file; SOURCE.md is written by fetch, not compared
    assert not any("differ" in n for n in res.notes)
    assert any("match no known variant" in n for n in res.notes)  # a toy archive is neither subset nor full


def test_interrupted_extraction_leaves_nothing(server, home, monkeypatch):
    server.files[DSADS_FILE] = dsads_uci_zip()

    def boom(*a, **k):
        raise KeyboardInterrupt

    monkeypatch.setattr(fetch_mod, "_finish", boom)
    with pytest.raises(KeyboardInterrupt):
        fetch("dsads", home, base_url=server.base_url)
    assert not (home / "dsads").exists()
    _no_leftovers(home, "dsads")
    with FileLock(home / ".inertia-downloads" / "dsads.lock", timeout=0):  # released
        pass


def test_keep_archive_is_reused(server, home):
    server.files[DSADS_FILE] = dsads_uci_zip()
    fetch("dsads", home, base_url=server.base_url, keep_archive=True)
    n = len(server.requests)
    res = fetch("dsads", home, base_url=server.base_url, keep_archive=True)
    assert len(server.requests) == n and res.sources[0]["reused"] is True


def test_opportunity_dat_checked_against_published_pointers(server, home, monkeypatch):
    dat = b"0 1 2 NaN\n33 4 5 6\n"
    spec = get("opportunity")
    monkeypatch.setitem(REGISTRY, "opportunity", dataclasses.replace(
        spec, dat_pointers=(("S1-ADL1.dat", sha256(dat), len(dat)),)))
    members = {"OpportunityUCIDataset/dataset/S1-ADL1.dat": dat,
               "OpportunityUCIDataset/dataset/column_names.txt": "Column: 1 MILLISEC\n",
               "OpportunityUCIDataset/dataset/label_legend.txt": "legend\n",
               "OpportunityUCIDataset/README": "readme\n",
               "OpportunityUCIDataset/doc/documentation.html": "<html/>",
               "OpportunityUCIDataset/scripts/benchmark/x.m": "code"}
    server.files[spec.sources[0].filename] = zip_bytes(members)
    fetch("opportunity", home, base_url=server.base_url)
    root = home / "opportunity"
    assert set(tree_files(root)) >= {"dataset/S1-ADL1.dat", "meta/column_names.txt", "meta/label_legend.txt",
                                     "meta/README", "meta/documentation.html", "meta/dat_lfs_pointers.txt",
                                     "meta/SOURCE.md"}
    rep = verify("opportunity", home)["opportunity"]
    assert [u.status for u in rep.user_files] == ["ok"] and rep.manifest.ok
    # a corrupted .dat in the archive is refused
    members["OpportunityUCIDataset/dataset/S1-ADL1.dat"] = dat.replace(b"33", b"34")
    server.files[spec.sources[0].filename] = zip_bytes(members)
    (home / FETCH_RECORD).unlink()
    with pytest.raises(FetchError, match="published sha256"):
        fetch("opportunity", home, base_url=server.base_url, reference_manifest=home / "none")


def test_unsafe_target_is_refused():
    with pytest.raises(FetchError, match="unsafe"):
        fetch_mod._safe_target("../etc/passwd", "x")
    with pytest.raises(FetchError, match="unsafe"):
        fetch_mod._safe_target("/abs", "x")
    assert fetch_mod._safe_target("data/a01/p1/s01.txt", "x") == "data/a01/p1/s01.txt"


def test_lfs_pointer_in_place_of_a_nested_zip(server, home):
    src = get("bandai-namco-motion").sources[0]
    pointer = "version https://git-lfs.github.com/spec/v1\noid sha256:abc\nsize 123456\n"
    part = "dataset/Bandai-Namco-Research-Motiondataset-{}/"
    members = {part.format(1) + "data.zip": pointer, part.format(2) + "data.zip": pointer}
    server.files[src.filename] = github_archive("Bandai-Namco-Research-Motiondataset", src.commit, members)
    with pytest.raises(FetchError, match="Git LFS pointers"):
        fetch("bandai-namco-motion", home, base_url=server.base_url)
    # the plain files next to a pointer are enough: the pointer is noted, not fatal
    bvh = "HIERARCHY\nROOT joint_Root\n{\n}\nMOTION\nFrames: 2\nFrame Time: 0.0333333\n0 0\n0 0\n"
    for n in (1, 2):
        members[part.format(n) + f"data/dataset-{n}_walk_normal_001.bvh"] = bvh
    inner = zip_bytes({"dataset-1_run_normal_001.bvh": bvh, "dataset-1_run_normal_001.json": "{}"})
    members[part.format(1) + "data.zip"] = inner  # a real nested data.zip for part 1
    server.files[src.filename] = github_archive("Bandai-Namco-Research-Motiondataset", src.commit, members)
    res = fetch("bandai-namco-motion", home, base_url=server.base_url)
    assert any("Git LFS" in n for n in res.notes)
    assert res.counts["part1_motions"] == 2 and res.counts["part2_motions"] == 1 and res.counts["frames"] == 6
    assert (home / "bandai-namco-motion" / "Bandai-Namco-Research-Motiondataset-1" / "data" /
            "dataset-1_run_normal_001.json").is_file()


def test_leftovers_of_a_killed_fetch_are_recovered(server, home):
    server.files[DSADS_FILE] = dsads_uci_zip()
    (home / ".inertia-tmp-dsads-abc" / "dsads" / "data").mkdir(parents=True)  # killed while extracting
    old = home / ".inertia-old-dsads-1234"  # killed between moving the old folder aside and the new one in
    (old / "data").mkdir(parents=True)
    (old / "MANIFEST.sha256").write_text("")
    res = fetch("dsads", home, base_url=server.base_url)
    assert any("put back dsads" in n for n in res.notes) and any("temporary folder" in n for n in res.notes)
    _no_leftovers(home, "dsads")
    assert (home / "dsads" / "data" / "a01" / "p1" / "s01.txt").is_file()
