#!/usr/bin/python3
"""Opens report pages in headless Chromium (Debian's chromium and chromium-driver, driven by
Debian's python3-selenium) and checks that they load as a reader would see them: every figure
drawn with a size, every image decoded, the 3D viewer ready with a non-blank picture (and again
after choosing another clump), nothing fetched from the network, no console error. Saves a
screenshot of each page (and of the viewer) and prints each page's size and open time.

usage: browser_test.py [--screenshots DIR] [--max-mb MB] [--expect-viewer PAGE]... PAGE...
The open times are printed, not checked (bench/report_open.sh measures them).
Exit status 0 when every page passes; each failure is printed with the page it is on.
"""

import argparse
import json
import os
import pathlib
import sys
import tempfile
import time

try:
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service
except ImportError:
    sys.exit("browser test: python3-selenium is not installed (Debian package python3-selenium)")

CHROMIUM = os.environ.get("PEBBLEDEM_CHROMIUM", "/usr/bin/chromium")
CHROMEDRIVER = os.environ.get("PEBBLEDEM_CHROMEDRIVER", "/usr/bin/chromedriver")

# What the page shows, read in the page itself.
PAGE_STATE = """
const figures = [...document.querySelectorAll('figure')];
const svgs = [...document.querySelectorAll('figure svg')].map(s => {
  const r = s.getBoundingClientRect(); return [r.width, r.height]; });
const images = [...document.images].map(i => [i.alt, i.complete, i.naturalWidth]);
const viewer = document.getElementById('viewer');
const fetched = performance.getEntriesByType('resource').map(e => e.name)
  .filter(n => !n.startsWith('data:'));
const nav = performance.getEntriesByType('navigation')[0];
return JSON.stringify({
  figures: figures.length, svgs, images, fetched,
  load_ms: nav ? nav.loadEventEnd : -1,
  viewer: viewer ? Object.assign({}, viewer.dataset) : null,
});
"""

# The share of the viewer's canvas that is not its background colour (0xf4f4f4).
CANVAS_COVER = """
const canvas = document.querySelector('#viewer canvas');
const copy = document.createElement('canvas');
copy.width = canvas.width; copy.height = canvas.height;
const g = copy.getContext('2d');
g.drawImage(canvas, 0, 0);
const px = g.getImageData(0, 0, copy.width, copy.height).data;
let drawn = 0;
for (let i = 0; i < px.length; i += 4) {
  if (Math.abs(px[i] - 244) + Math.abs(px[i + 1] - 244) + Math.abs(px[i + 2] - 244) > 24) ++drawn;
}
return drawn / (px.length / 4);
"""


def browser():
    for program in (CHROMIUM, CHROMEDRIVER):
        if not os.access(program, os.X_OK):
            sys.exit(f"browser test: {program} is not installed "
                     "(Debian packages chromium and chromium-driver)")
    options = webdriver.ChromeOptions()
    options.binary_location = CHROMIUM
    for flag in ("--headless=new", "--no-sandbox", "--disable-dev-shm-usage",
                 "--disable-background-networking", "--no-first-run",
                 "--disable-extensions", "--window-size=1280,1600",
                 # WebGL without a GPU: Chromium's software renderer.
                 "--use-angle=swiftshader", "--enable-unsafe-swiftshader"):
        options.add_argument(flag)
    options.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    return webdriver.Chrome(service=Service(executable_path=CHROMEDRIVER), options=options)


def wait_viewer(driver, timeout_s=60.0):
    """Waits until the page has loaded and the viewer (if any) is no longer loading; returns
    what the page shows."""
    deadline = time.monotonic() + timeout_s
    while True:
        state = json.loads(driver.execute_script(PAGE_STATE))
        loaded = state["load_ms"] > 0
        if loaded and (state["viewer"] is None or state["viewer"].get("state") != "loading"):
            return state
        if time.monotonic() > deadline:
            return state
        time.sleep(0.05)


def check_page(driver, page, args, failures, echo=True):
    def fail(message):
        failures.append(f"{page}: {message}")
        if echo:
            print(f"FAIL {page}: {message}")

    size_mb = page.stat().st_size / 1e6
    driver.get(page.resolve().as_uri())
    state = wait_viewer(driver)
    # Opened: the load event (every figure, image and table laid out), from the navigation.
    open_s = state["load_ms"] / 1000
    ready = state["viewer"] and state["viewer"].get("readyMs")
    print(("  (control) " if not echo else "") + f"{page}: {size_mb:.2f} MB, {state['figures']} figures, {len(state['images'])} images, "
          f"opened (load event) in {open_s:.2f} s"
          + (f", 3D viewer ready at {int(ready) / 1000:.2f} s" if ready else ""))
    if state["figures"] == 0:
        fail("no figure on the page")
    for k, (w, h) in enumerate(state["svgs"]):
        if w < 50 or h < 50:
            fail(f"figure SVG {k} is drawn {w:.0f} x {h:.0f} px: expected at least 50 x 50")
    for alt, complete, width in state["images"]:
        if not complete or width == 0:
            fail(f"image '{alt}' did not decode")
    if state["fetched"]:
        fail(f"the page fetched {state['fetched']}: expected nothing")
    if args.max_mb and size_mb > args.max_mb:
        fail(f"{size_mb:.2f} MB: expected under {args.max_mb} MB")

    viewer = state["viewer"]
    if page in args.expect_viewer and viewer is None:
        fail("no 3D viewer on the page")
    if viewer is not None:
        if viewer.get("state") != "ready":
            fail(f"the 3D viewer is '{viewer.get('state')}': expected 'ready'")
        else:
            cover = driver.execute_script(CANVAS_COVER)
            print(f"  viewer: {viewer.get('clump')}, {viewer.get('triangles')} triangles, "
                  f"{100 * cover:.1f} % of the canvas drawn")
            if int(viewer.get("triangles", "0")) < 100:
                fail(f"the viewer shows {viewer.get('triangles')} triangles: expected a mesh")
            if cover < 0.02:
                fail(f"the viewer's canvas is blank ({100 * cover:.2f} % drawn)")
            # Another clump: choose the last one in the list.
            first = viewer.get("clump")
            driver.execute_script("""
const s = document.querySelector('#viewer select');
s.selectedIndex = s.options.length - 1;
s.dispatchEvent(new Event('change'));""")
            again = wait_viewer(driver)["viewer"]
            if again.get("state") != "ready" or again.get("clump") == first:
                fail(f"choosing another clump left the viewer '{again.get('state')}' on "
                     f"'{again.get('clump')}'")
        if args.screenshots:
            element = driver.find_element("id", "viewer")
            element.screenshot(str(args.screenshots / f"{page.parent.name}_viewer.png"))

    errors = [e for e in driver.get_log("browser") if e.get("level") == "SEVERE"]
    for e in errors:
        fail(f"console error: {e.get('message')}")
    if args.screenshots:
        driver.execute_script("window.scrollTo(0, 0)")
        driver.save_screenshot(str(args.screenshots / f"{page.parent.name}_page.png"))


def negative_control(driver, page, args):
    """The same checks on a broken copy of a viewer page (an image that does not decode, the
    first clump's glTF corrupted, a script error) must fail, or the checks themselves are
    broken. Returns the failures that were expected but not found."""
    html = page.read_text()
    start = html.index('id="viewer-meshes">{"') + len('id="viewer-meshes">{"')
    value = html.index('": "', start) + 4
    html = (html[:value] + "AAAA" + html[html.index('"', value):])
    html = html.replace("</body>", '<img alt="broken" src="data:image/png;base64,AAAA">'
                        "<script>undefinedFunction()</script></body>")
    with tempfile.TemporaryDirectory() as tmp:
        broken = pathlib.Path(tmp) / "broken" / "report.html"
        broken.parent.mkdir()
        broken.write_text(html)
        found = []
        quiet = argparse.Namespace(max_mb=0, expect_viewer=[broken], screenshots=None)
        check_page(driver, broken, quiet, found, echo=False)
    missing = [want for want in ("image 'broken' did not decode", "the 3D viewer is 'error'",
                                 "console error")
               if not any(want in f for f in found)]
    print(f"negative control: {len(found)} failures found on a broken page"
          + (f"; not found: {missing}" if missing else ""))
    return missing


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("pages", nargs="+", type=pathlib.Path)
    parser.add_argument("--screenshots", type=pathlib.Path)
    parser.add_argument("--max-mb", type=float, default=0.0)
    parser.add_argument("--expect-viewer", type=pathlib.Path, action="append", default=[],
                        help="a page that must have the 3D viewer")
    args = parser.parse_args()
    if args.screenshots:
        args.screenshots.mkdir(parents=True, exist_ok=True)
    failures = []
    driver = browser()
    try:
        for page in args.pages:
            if not page.is_file():
                failures.append(f"{page}: no such page")
                print(f"FAIL {page}: no such page")
                continue
            check_page(driver, page, args, failures)
        for page in args.expect_viewer[:1]:
            if page.is_file():
                failures += [f"negative control: no '{m}'"
                             for m in negative_control(driver, page, args)]
    finally:
        driver.quit()
    print(f"{len(args.pages)} pages, {len(failures)} failures")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
