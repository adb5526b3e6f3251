"""The HTML report in a real headless browser (Chromium from the system package, driven by selenium): it loads
offline (every host unresolvable), shows its figures (each image decoded, non-zero size) and logs no console error.

Skipped without a browser only outside CI: with ``CI`` set or ``INERTIA_REQUIRE_BROWSER=1`` it fails instead."""

from __future__ import annotations

import os
import shutil

import pytest

from inertia.legagility import analyze_session, simulate_session
from inertia.legagility.report import report_html, write_report


def _need_browser() -> tuple[str, str]:
    chrome = shutil.which("chromium") or shutil.which("chromium-browser")
    driver = shutil.which("chromedriver")
    try:
        import selenium  # noqa: F401
    except ImportError:
        driver = None
    if chrome and driver:
        return chrome, driver
    msg = ("headless browser missing: apt-get install chromium chromium-driver and pip install selenium "
           f"(chromium={chrome}, chromedriver={driver})")
    if os.environ.get("CI") or os.environ.get("INERTIA_REQUIRE_BROWSER") == "1":
        pytest.fail(msg)
    pytest.skip(msg)


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    sim = simulate_session("pd-updrs1", 4)
    res = analyze_session(sim.left.stream(), sim.right.stream())
    path = tmp_path_factory.mktemp("report") / "report.html"
    write_report(path, res)
    return path


def test_report_is_self_contained(report):
    text = report.read_text(encoding="utf-8")
    assert "http://" not in text and "https://" not in text and "<script" not in text
    assert text.count("data:image/png;base64,") >= 6


def test_report_opens_offline_in_chromium_with_figures_and_no_console_error(report):
    chrome, driver = _need_browser()
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    opts = webdriver.ChromeOptions()
    opts.binary_location = chrome
    for a in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage",
              "--disable-background-networking", "--host-resolver-rules=MAP * ~NOTFOUND"):
        opts.add_argument(a)
    opts.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    browser = webdriver.Chrome(service=Service(executable_path=driver), options=opts)
    try:
        browser.get(report.as_uri())
        images = browser.execute_script(
            "return Array.from(document.images).map(i => [i.complete, i.naturalWidth, i.naturalHeight])")
        assert len(images) >= 6
        assert all(c and w > 100 and h > 100 for c, w, h in images), images
        assert "UPDRS estimate: 1" in browser.find_element("tag name", "body").text
        errors = [e for e in browser.get_log("browser") if e["level"] in ("SEVERE", "ERROR")]
        assert errors == []
    finally:
        browser.quit()


def test_report_of_a_missing_leg_still_renders():
    sim = simulate_session("healthy", 1)
    text = report_html(analyze_session(sim.left.stream(), None))
    assert "missing" in text and "right leg is missing" in text
