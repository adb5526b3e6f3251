"""Fixtures of the fetch tests: a local archive server on 127.0.0.1 and an empty data home."""

import pytest

from tests.datasets import ArchiveServer


@pytest.fixture
def server():
    with ArchiveServer() as s:
        yield s


@pytest.fixture
def home(tmp_path, monkeypatch):
    for var in ("INERTIA_FETCH_BASE_URL", "INERTIA_FETCH_URL_DSADS", "INERTIA_DATA"):
        monkeypatch.delenv(var, raising=False)
    h = tmp_path / "home"
    h.mkdir()
    return h
