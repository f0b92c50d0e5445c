"""Screenshots of the built docs site with a headless Chromium: the landing page, one API page
and one tutorial, as PNG files to look at (docs/site.md).

    python scripts/screenshot_docs.py                 # builds the site into a temp dir first
    python scripts/screenshot_docs.py --site site     # or uses a built one
    python scripts/screenshot_docs.py --out shots --page api/gp.html --height 2400

Chromium comes from the system (``apt-get install chromium``): it is not a Python package, so
the lock cannot bring it, and this is a script for a look, not a test. The pages are opened
from the file system (``file://``), as a reader opens the folder.
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PAGES = ("index.html", "api/gp.html", "tutorials/own_robot_log.html")
BROWSERS = ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable")


def find_browser() -> str:
    for name in BROWSERS:
        found = shutil.which(name)
        if found:
            return found
    sys.exit("screenshot_docs: no Chromium found (tried " + ", ".join(BROWSERS) + "); "
             "install it with: apt-get install chromium")


def build_site(into: Path) -> Path:
    env = {**os.environ, "MPLBACKEND": "Agg", "NO_MKDOCS_2_WARNING": "1"}
    mkdocs = Path(sys.executable).with_name("mkdocs")
    subprocess.run([str(mkdocs), "build", "--strict", "--quiet", "-d", str(into)], cwd=ROOT,
                   env=env, check=True)
    return into


def screenshot(browser: str, page: Path, out: Path, width: int, height: int) -> None:
    # A fresh profile each time: no first-run state, nothing left in the user's profile.
    with tempfile.TemporaryDirectory() as profile:
        subprocess.run([browser, "--headless", "--no-sandbox", "--disable-gpu",
                        "--hide-scrollbars", f"--user-data-dir={profile}",
                        f"--window-size={width},{height}", f"--screenshot={out}",
                        "--virtual-time-budget=5000", page.resolve().as_uri()],
                       check=True, capture_output=True, timeout=120)
    if not out.is_file() or out.stat().st_size == 0:
        sys.exit(f"screenshot_docs: Chromium wrote no image for {page}")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--site", type=Path, help="a built site (default: build one now)")
    parser.add_argument("--out", type=Path, default=ROOT / "site-screenshots",
                        help="folder for the PNG files (default: site-screenshots/)")
    parser.add_argument("--page", action="append", dest="pages",
                        help=f"a page of the site, repeatable (default: {', '.join(PAGES)})")
    parser.add_argument("--width", type=int, default=1280)
    parser.add_argument("--height", type=int, default=1800)
    args = parser.parse_args(argv)
    browser = find_browser()
    with tempfile.TemporaryDirectory() as tmp:
        site = args.site if args.site else build_site(Path(tmp) / "site")
        args.out.mkdir(parents=True, exist_ok=True)
        for name in args.pages or PAGES:
            page = site / name
            if not page.is_file():
                sys.exit(f"screenshot_docs: {page} is not a page of the site")
            out = args.out / (name.replace("/", "_").removesuffix(".html") + ".png")
            screenshot(browser, page, out, args.width, args.height)
            print(out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
