"""Opens a gran-node report (index.html) in headless Chromium and checks it renders.

Usage: browser_report.py INDEX_HTML SCREENSHOT_PNG

Fails (exit 1, one line per problem) on any <img> that did not load (naturalWidth 0), on
any console error, on a page wider than the 1280 px window (scrollWidth), on a figure
without a caption and on a table cell that reads null (an absent number must be a dash
with its reason). Saves a
screenshot of the page either way. Needs chromium and chromium-driver (Debian) and
selenium (tests/python/requirements.txt).
"""

import pathlib
import shutil
import sys

from selenium import webdriver
from selenium.webdriver.chrome.service import Service


def main() -> int:
    page, shot = pathlib.Path(sys.argv[1]).resolve(), pathlib.Path(sys.argv[2])
    opts = webdriver.ChromeOptions()
    for a in ["--headless=new", "--no-sandbox", "--disable-gpu", "--window-size=1280,1000"]:
        opts.add_argument(a)
    opts.binary_location = shutil.which("chromium") or "/usr/bin/chromium"
    opts.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    driver_path = shutil.which("chromedriver") or "/usr/bin/chromedriver"
    d = webdriver.Chrome(service=Service(driver_path), options=opts)
    problems = []
    try:
        d.get(page.as_uri())
        d.execute_async_script(
            "const done = arguments[arguments.length - 1];"
            "Promise.all([...document.images].map(i => i.complete ? 0 :"
            " new Promise(r => { i.onload = i.onerror = r; }))).then(() => done(0));"
        )
        images = d.execute_script(
            "return [...document.images].map(i => [i.getAttribute('src'), i.naturalWidth]);"
        )
        if not images:
            problems.append("no images on the page")
        for src, width in images:
            if width == 0:
                problems.append(f"image did not load: {src}")
        figures = d.execute_script(
            "return [...document.querySelectorAll('figure')].map(f =>"
            " [f.querySelector('img') ? f.querySelector('img').getAttribute('src') : '',"
            "  f.querySelector('figcaption') ? f.querySelector('figcaption').innerText.trim() : '']);"
        )
        if not figures:
            problems.append("no figures with captions")
        for src, caption in figures:
            if not caption:
                problems.append(f"figure without a caption: {src}")
        cells = d.execute_script(
            "return [...document.querySelectorAll('td')].map(c => c.innerText.trim());"
        )
        for c in cells:
            if c in ("null", "NaN", "undefined") or "null" in c.split():
                problems.append(f"table cell reads {c!r}")
        width = d.execute_script("return document.documentElement.scrollWidth;")
        if width > 1280:
            problems.append(f"page is {width} px wide at a 1280 px window")
        for entry in d.get_log("browser"):
            if entry.get("level") == "SEVERE":
                problems.append(f"console error: {entry.get('message')}")
        shot.parent.mkdir(parents=True, exist_ok=True)
        d.set_window_size(1280, max(1000, d.execute_script("return document.body.scrollHeight;")))
        d.save_screenshot(str(shot))
        print(f"{len(images)} images loaded, page {width} px wide; screenshot {shot}")
    finally:
        d.quit()
    for p in problems:
        print(p, file=sys.stderr)
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
