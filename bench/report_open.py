#!/usr/bin/python3
"""How long the report pages take to open in headless Chromium (Debian's chromium, driven by
python3-selenium as in tests/report/browser_test.py), against a baseline page opened in the same
run by the same browser: a page of one line of text (what a browser costs to open anything).

    bench/report_open.py DEMO_DIR [--repeats N]

DEMO_DIR is the output of `pebbledem demo` (its report.html and run/report.html), or a library
folder that `pebbledem report` wrote a page for (its report.html alone). Each page is
opened N times (default 7) in a fresh tab of one browser; the median of the load event (every
figure, image and table laid out) and of the 3D viewer's ready time are printed, with the page's
size and the ratio to the baseline's median. Run it alone on the machine.
"""

import argparse
import json
import pathlib
import statistics
import sys
import tempfile

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent.parent / "tests" / "report"))
import browser_test  # noqa: E402  (the same browser, flags and page state)


def open_times(driver, page, repeats):
    load, ready = [], []
    for _ in range(repeats):
        driver.get("about:blank")
        driver.get(page.resolve().as_uri())
        state = browser_test.wait_viewer(driver)
        load.append(state["load_ms"] / 1000)
        if state["viewer"] and state["viewer"].get("readyMs"):
            ready.append(int(state["viewer"]["readyMs"]) / 1000)
    return statistics.median(load), (statistics.median(ready) if ready else None)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("demo", type=pathlib.Path)
    parser.add_argument("--repeats", type=int, default=7)
    args = parser.parse_args()
    pages = [args.demo / "report.html", args.demo / "run" / "report.html"]
    if not pages[1].is_file():
        pages.pop()  # a library's page alone
    if not pages[0].is_file():
        sys.exit(f"report_open: {pages[0]} not found: run `pebbledem demo -o {args.demo}` first")
    with tempfile.TemporaryDirectory() as tmp:
        baseline = pathlib.Path(tmp) / "baseline.html"
        baseline.write_text("<!DOCTYPE html><html><body><p>baseline</p></body></html>\n")
        driver = browser_test.browser()
        try:
            base_load, _ = open_times(driver, baseline, args.repeats)
            rows = [(p, p.stat().st_size / 1e6, *open_times(driver, p, args.repeats))
                    for p in pages]
        finally:
            driver.quit()
    print(f"{'page':<48} {'MB':>7} {'load_s':>8} {'x_base':>8} {'viewer_s':>9}")
    print(f"{'baseline (one line of text)':<48} {0:7.2f} {base_load:8.3f} {1:8.1f} {'-':>9}")
    for page, mb, load, ready in rows:
        print(f"{str(page):<48} {mb:7.2f} {load:8.3f} {load / base_load:8.1f} "
              f"{(f'{ready:.3f}' if ready else '-'):>9}")
    print(json.dumps({"repeats": args.repeats, "baseline_load_s": base_load,
                      "pages": [{"page": str(p), "mb": mb, "load_s": load, "viewer_ready_s": r}
                                for p, mb, load, r in rows]}))


if __name__ == "__main__":
    main()
