"""tests/helpers/browser.py's reuse of a virtual-time dump: one browser per page state."""

from __future__ import annotations

import os
import subprocess

from helpers import browser


def test_a_dump_is_reused_until_the_page_or_a_file_beside_it_changes(tmp_path, monkeypatch):
    runs = []

    def fake_browser(name, cmd, timeout_s):
        runs.append(cmd)
        return subprocess.CompletedProcess(cmd, 0, stdout=f"<html>{len(runs)}</html>", stderr="")

    monkeypatch.setattr(browser, "find_browser", lambda: "chromium")
    monkeypatch.setattr(browser, "_run_browser", fake_browser)
    monkeypatch.setattr(browser, "_DUMPS", {})
    page = tmp_path / "report.html"
    page.write_text("<html></html>")
    first = browser.dump_dom(page, fragment="test")
    assert browser.dump_dom(page, fragment="test") == first and len(runs) == 1
    assert browser.dump_dom(page) != first  # another fragment: another opening
    sidecar = tmp_path / "plotly.min.js"
    sidecar.write_text("a")
    assert browser.dump_dom(page, fragment="test") != first  # a file beside it changed
    os.utime(page, ns=(0, 0))
    browser.dump_dom(page, fragment="test")
    assert len(runs) == 4
    browser.dump_dom(page, virtual_time_ms=None)
    browser.dump_dom(page, virtual_time_ms=None)  # the real clock: a fresh browser each time
    assert len(runs) == 6
