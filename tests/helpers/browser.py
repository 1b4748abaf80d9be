"""Screenshots and DOM dumps of HTML pages (the study report) with headless Chromium.

``render_to_png`` runs the browser once per page (``dump_dom`` likewise, printing the
DOM after the page's scripts ran), with a fresh temporary
profile and every background service off (no sync, updates, QUIC or first-run
pages), so it needs no network and leaves nothing behind.  The browser is
``$ARMOPT_BROWSER`` when set, else the first of chromium, chromium-browser,
google-chrome and google-chrome-stable found (/usr/bin/chromium first).

    python tests/helpers/browser.py REPORT.html OUT.png [--width W] [--height H]
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

_CANDIDATES = ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable")


class BrowserNotFound(RuntimeError):
    """No Chromium-family browser is installed."""


class RenderError(RuntimeError):
    """The browser ran but wrote no screenshot."""


def find_browser() -> str | None:
    """The path of a Chromium-family browser, or None."""
    env = os.environ.get("ARMOPT_BROWSER")
    if env:
        return shutil.which(env) or (env if Path(env).is_file() else None)
    if Path("/usr/bin/chromium").is_file():
        return "/usr/bin/chromium"
    for name in _CANDIDATES:
        found = shutil.which(name)
        if found:
            return found
    return None


def browser_command(
    browser: str, url: str, png_path: Path, *, width: int, height: int, profile_dir: str
) -> list[str]:
    return [
        browser,
        "--headless",
        "--no-sandbox",
        "--disable-gpu",
        "--disable-quic",
        "--no-first-run",
        "--disable-background-networking",
        "--disable-component-update",
        "--disable-sync",
        "--disable-default-apps",
        "--disable-extensions",
        "--hide-scrollbars",
        "--mute-audio",
        f"--user-data-dir={profile_dir}",
        f"--screenshot={png_path}",
        f"--window-size={width},{height}",
        url,
    ]


def render_to_png(
    html_path: str | Path,
    png_path: str | Path,
    *,
    width: int = 1400,
    height: int = 3000,
    timeout_s: float = 60,
    virtual_time_ms: int | None = None,
) -> Path:
    """Screenshot the top ``width`` x ``height`` pixels of the page ``html_path`` into
    ``png_path``; raise BrowserNotFound without a browser, RenderError if it fails.
    ``virtual_time_ms``: let the page's timers and scripts run that long in virtual time
    first (a page that draws after its load event); None: shoot at the load event."""
    html_path = Path(html_path).resolve()
    png_path = Path(png_path).resolve()
    if not html_path.is_file():
        raise FileNotFoundError(f"no such page: {html_path}")
    browser = find_browser()
    if browser is None:
        raise BrowserNotFound(
            "no Chromium found (looked for $ARMOPT_BROWSER, "
            + ", ".join(_CANDIDATES)
            + "); install one, e.g. `apt-get install chromium` on Debian"
        )
    png_path.parent.mkdir(parents=True, exist_ok=True)
    png_path.unlink(missing_ok=True)
    with tempfile.TemporaryDirectory(prefix="armopt-chromium-") as profile:
        cmd = browser_command(
            browser,
            html_path.as_uri(),
            png_path,
            width=width,
            height=height,
            profile_dir=profile,
        )
        if virtual_time_ms is not None:
            cmd[-1:-1] = [f"--virtual-time-budget={virtual_time_ms}"]
        proc = _run_browser(browser, cmd, timeout_s)
    if not png_path.is_file() or png_path.stat().st_size == 0:
        raise RenderError(_failure(browser, "wrote no screenshot", proc))
    return png_path


def _run_browser(browser: str, cmd: list[str], timeout_s: float):
    """Run the headless browser, its output captured; RenderError on a timeout."""
    try:
        return subprocess.run(
            cmd,
            capture_output=True,
            text=True,
            timeout=timeout_s,
            check=False,
            stdin=subprocess.DEVNULL,
        )
    except subprocess.TimeoutExpired:
        raise RenderError(f"{browser} took longer than {timeout_s:g} s") from None


def _failure(browser: str, what: str, proc) -> str:
    """Why a browser run gave nothing: its exit code and the end of its stderr."""
    tail = "\n".join((proc.stderr or "").strip().splitlines()[-8:])
    return f"{browser} {what} (exit {proc.returncode}):\n{tail}"


def dump_dom(
    html_path: str | Path,
    *,
    fragment: str = "",
    width: int = 1400,
    height: int = 3000,
    virtual_time_ms: int | None = 20000,
    timeout_s: float = 120,
) -> str:
    """The page's DOM after its scripts ran (Chromium's ``--dump-dom``), the page opened
    at ``html_path#fragment``.  ``virtual_time_ms``: how long the page's clock may run
    (timers and promises settle in virtual time, so this is not a wall-clock wait); None:
    the DOM at the load event, on the real clock (for timing the page).
    BrowserNotFound without a browser, RenderError if it prints no document.

    A virtual-time dump of a page whose folder has not changed since it was dumped is the
    one already made (``_DUMPS``): its scripts run on virtual time, so a second browser
    would print the same document, and one costs some 5 CPU-s.  A real-clock dump is
    always a fresh browser."""
    html_path = Path(html_path).resolve()
    if not html_path.is_file():
        raise FileNotFoundError(f"no such page: {html_path}")
    if virtual_time_ms is None:
        return _dump_dom(html_path, fragment, width, height, virtual_time_ms, timeout_s)
    key = (html_path, fragment, width, height, virtual_time_ms, _folder_state(html_path))
    if key not in _DUMPS:
        _DUMPS[key] = _dump_dom(html_path, fragment, width, height, virtual_time_ms, timeout_s)
    return _DUMPS[key]


#: Virtual-time dumps already made in this process, by page, arguments and folder state.
_DUMPS: dict[tuple, str] = {}


def _folder_state(html_path: Path) -> tuple:
    """What the page loads from: every file beside it, by name, size and modification
    time (a sidecar such as plotly.min.js changes the document as the page does)."""
    stats = ((p.name, p.stat()) for p in html_path.parent.iterdir())
    return tuple(sorted((name, st.st_size, st.st_mtime_ns) for name, st in stats))


def _dump_dom(
    html_path: Path,
    fragment: str,
    width: int,
    height: int,
    virtual_time_ms: int | None,
    timeout_s: float,
) -> str:
    """One headless browser's ``--dump-dom`` of ``html_path#fragment`` (see dump_dom)."""
    browser = find_browser()
    if browser is None:
        raise BrowserNotFound("no Chromium found (looked for $ARMOPT_BROWSER, chromium, ...)")
    url = html_path.as_uri() + (f"#{fragment}" if fragment else "")
    with tempfile.TemporaryDirectory(prefix="armopt-chromium-") as profile:
        cmd = browser_command(
            browser,
            url,
            Path(profile) / "unused.png",
            width=width,
            height=height,
            profile_dir=profile,
        )
        cmd = [c for c in cmd if not c.startswith("--screenshot")]
        cmd[-1:-1] = ["--dump-dom"]
        if virtual_time_ms is not None:
            cmd[-1:-1] = [f"--virtual-time-budget={virtual_time_ms}"]
        proc = _run_browser(browser, cmd, timeout_s)
    if "<html" not in proc.stdout.lower():
        raise RenderError(_failure(browser, "dumped no document", proc))
    return proc.stdout


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m helpers.browser",
        description="Screenshot an HTML page (e.g. a study's report.html) with headless Chromium.",
    )
    parser.add_argument("html", help="the page, e.g. results/smoke/report.html")
    parser.add_argument("png", help="the screenshot to write")
    parser.add_argument("--width", type=int, default=1400, help="pixels (default 1400)")
    parser.add_argument("--height", type=int, default=3000, help="pixels (default 3000)")
    parser.add_argument("--timeout", type=float, default=60, help="seconds (default 60)")
    args = parser.parse_args(argv)
    try:
        out = render_to_png(
            args.html, args.png, width=args.width, height=args.height, timeout_s=args.timeout
        )
    except (BrowserNotFound, RenderError, FileNotFoundError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
