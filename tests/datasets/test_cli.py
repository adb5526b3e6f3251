"""``inertia datasets list | fetch | verify`` through the real root app."""

from __future__ import annotations

import json

import pytest
from typer.testing import CliRunner

from inertia.cli.main import app
from inertia.core.errors import FetchError
from inertia.datasets.registry import get
from tests.datasets import ArchiveServer, dsads_uci_zip, github_archive

runner = CliRunner()


@pytest.fixture
def env(tmp_path, monkeypatch):
    monkeypatch.setenv("INERTIA_DATA", str(tmp_path))
    monkeypatch.delenv("INERTIA_FETCH_BASE_URL", raising=False)
    monkeypatch.delenv("INERTIA_FETCH_URL_DSADS", raising=False)
    return tmp_path


def test_list(env):
    (env / "broad").mkdir()
    res = runner.invoke(app, ["datasets", "list", "--json"])
    assert res.exit_code == 0, res.output
    d = json.loads(res.output)
    assert [r["name"] for r in d["datasets"]][:3] == ["bandai-namco-motion", "broad", "dsads"]
    assert {r["name"]: r["present"] for r in d["datasets"]}["broad"] is True
    res = runner.invoke(app, ["datasets", "list"])
    assert res.exit_code == 0 and "opportunity" in res.output


def test_fetch_then_verify(env):
    with ArchiveServer() as server:
        server.files["x.zip"] = dsads_uci_zip()
        res = runner.invoke(app, ["datasets", "fetch", "dsads", "--url", server.url("x.zip")])
        assert res.exit_code == 0, res.output
        out = " ".join(res.output.split())
        assert "laid out at" in out and "recorded as first download" in out and "dsads [uci] download" in out
    assert (env / "dsads" / "MANIFEST.sha256").is_file()
    res = runner.invoke(app, ["datasets", "verify", "dsads", "--json"])
    rep = json.loads(res.stdout)  # the progress bar is on stderr
    assert rep["datasets"][0]["manifest"]["status"] == "ok"
    assert rep["datasets"][0]["variant"] is None and res.exit_code == 1  # a toy archive is no known variant
    res = runner.invoke(app, ["datasets", "verify", "broad"])
    out = " ".join(res.output.split())
    assert res.exit_code == 1 and "absent" in out and "inertia datasets fetch broad" in out
    res = runner.invoke(app, ["datasets", "verify"])  # absent datasets do not fail the whole home
    assert "absent" in res.output


def test_fetch_failure_is_an_inertia_error(env):
    with ArchiveServer() as server:
        server.files["x.zip"] = dsads_uci_zip()
        res = runner.invoke(app, ["datasets", "fetch", "dsads", "--url", server.url("x.zip"), "--size", "3"])
    assert isinstance(res.exception, FetchError)  # main() turns it into "error: ..." and exit code 1
    assert not (env / "dsads").exists()


def test_fetch_two_archives_by_key(env):
    qmt, imt = get("qmt-fullbody").sources
    with ArchiveServer() as server:
        server.files["q.zip"] = github_archive("qmt", qmt.commit, {"examples/full_body_example_data.mat": b"m"})
        server.files["i.zip"] = github_archive("imt", imt.commit, {"examples/data/head_chest/head.csv": "h"})
        res = runner.invoke(app, ["datasets", "fetch", "qmt-fullbody", "--url", f"imt={server.url('i.zip')}",
                                  "--url", f"qmt={server.url('q.zip')}", "--json"])
    assert res.exit_code == 0, res.output
    assert (env / "qmt-fullbody" / "imt-dot" / "head_chest" / "head.csv").is_file()
