#!/usr/bin/env python3
"""Opens the results page of viz/html.hpp in headless Chromium and checks that it works.

usage: chromium_check.py TEST_HTML_BINARY WORK_DIR

1. Runs TEST_HTML_BINARY (tests/viz/test_html.cpp) with the filter
   HtmlPage.WritesTheBrowserCheckPage to write WORK_DIR/page.html from the sample data.
2. Loads the page with --dump-dom: the page's #status element must say "ok" (the script sets it
   after drawing every panel, or "error: ..." when it fails), its data-panels attribute must list
   one canvas per panel of the page's data, and Chromium's log must hold no "Uncaught" error.
3. Takes a screenshot at the same window size and decodes the PNG (zlib only): inside every
   panel's canvas there must be pixels of the figures' colour (#1f3a93).

Chromium is found on PATH (chromium, chromium-browser, google-chrome); if it is missing and this
runs as root, `apt-get install -y chromium` is tried once. Without a browser the check prints
that it skipped and exits with 77 (ctest's SKIP_RETURN_CODE). Standard library only.
"""
import os
import re
import shutil
import struct
import subprocess
import sys
import zlib

SKIP = 77
WINDOW = (1400, 1400)
INK = (0x1F, 0x3A, 0x93)  # the figures' stroke colour in html.hpp
MIN_INK_PIXELS = 40


def find_browser():
    for name in ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable"):
        path = shutil.which(name)
        if path:
            return path
    return None


def install_browser():
    if not hasattr(os, "geteuid") or os.geteuid() != 0 or shutil.which("apt-get") is None:
        return
    print("chromium_check: chromium is missing; running apt-get install -y chromium", flush=True)
    env = dict(os.environ, DEBIAN_FRONTEND="noninteractive")
    if subprocess.run(["apt-get", "install", "-y", "chromium"], env=env).returncode != 0:
        subprocess.run(["apt-get", "update"], env=env)
        subprocess.run(["apt-get", "install", "-y", "chromium"], env=env)


def run_browser(browser, args, page, work):
    cmd = [browser, "--headless", "--no-sandbox", "--disable-gpu", "--force-device-scale-factor=1",
           "--hide-scrollbars", "--enable-logging=stderr", "--v=0",
           "--user-data-dir=" + os.path.join(work, "profile"),
           "--window-size=%d,%d" % WINDOW, "--virtual-time-budget=3000"] + args + ["file://" + page]
    return subprocess.run(cmd, cwd=work, stdout=subprocess.PIPE, stderr=subprocess.PIPE, timeout=180)


def read_png(path):
    """(width, height, rows of RGB(A) bytes, bytes per pixel) of an 8-bit non-interlaced PNG."""
    with open(path, "rb") as f:
        data = f.read()
    if data[:8] != b"\x89PNG\r\n\x1a\n":
        raise ValueError("not a PNG file")
    at, idat, width, height, bpp = 8, b"", 0, 0, 0
    while at < len(data):
        (length,) = struct.unpack(">I", data[at:at + 4])
        kind = data[at + 4:at + 8]
        body = data[at + 8:at + 8 + length]
        at += 12 + length
        if kind == b"IHDR":
            width, height, depth, colour, _, _, interlace = struct.unpack(">IIBBBBB", body)
            if depth != 8 or colour not in (2, 6) or interlace != 0:
                raise ValueError("PNG depth %d colour type %d interlace %d not handled" % (depth, colour, interlace))
            bpp = 3 if colour == 2 else 4
        elif kind == b"IDAT":
            idat += body
        elif kind == b"IEND":
            break
    raw = zlib.decompress(idat)
    stride = width * bpp
    rows, prev, pos = [], bytearray(stride), 0
    for _ in range(height):
        kind, line = raw[pos], bytearray(raw[pos + 1:pos + 1 + stride])
        pos += 1 + stride
        for i in range(stride):
            a = line[i - bpp] if i >= bpp else 0
            b = prev[i]
            c = prev[i - bpp] if i >= bpp else 0
            if kind == 1:
                line[i] = (line[i] + a) & 255
            elif kind == 2:
                line[i] = (line[i] + b) & 255
            elif kind == 3:
                line[i] = (line[i] + ((a + b) >> 1)) & 255
            elif kind == 4:
                p = a + b - c
                pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                line[i] = (line[i] + (a if pa <= pb and pa <= pc else b if pb <= pc else c)) & 255
        rows.append(line)
        prev = line
    return width, height, rows, bpp


def main():
    if len(sys.argv) != 3:
        print(__doc__)
        return 2
    binary, work = sys.argv[1], os.path.abspath(sys.argv[2])
    os.makedirs(work, exist_ok=True)
    browser = find_browser()
    if browser is None:
        install_browser()
        browser = find_browser()
    if browser is None:
        print("chromium_check: SKIPPED, no chromium on PATH (install it with apt-get install chromium)")
        return SKIP

    page = os.path.join(work, "page.html")
    if os.path.exists(page):
        os.remove(page)
    made = subprocess.run([binary, "--gtest_filter=HtmlPage.WritesTheBrowserCheckPage"],
                          env=dict(os.environ, DEEPSIG_HTML_OUT=page), stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
    if made.returncode != 0 or not os.path.exists(page):
        print("chromium_check: FAILED to write the page:\n" + made.stdout.decode(errors="replace"))
        return 1
    with open(page, encoding="utf-8", errors="replace") as f:
        panels = f.read().count('{"caption": ')
    failures = []

    dom = run_browser(browser, ["--dump-dom"], page, work)
    html = dom.stdout.decode("utf-8", errors="replace")
    log = dom.stderr.decode("utf-8", errors="replace")
    m = re.search(r'<p id="status"([^>]*)>(.*?)</p>', html, re.S)
    if m is None:
        failures.append("no #status element in the DOM (exit %d): %s" % (dom.returncode, log[-2000:]))
        rects = []
    else:
        status = m.group(2).strip()
        if status != "ok":
            failures.append("page status is %r" % status)
        attr = re.search(r'data-panels="([^"]*)"', m.group(1))
        rects = [tuple(int(v) for v in r.split(",")) for r in attr.group(1).split(";")] if attr and attr.group(1) else []
        if len(rects) != panels:
            failures.append("%d canvases drawn for %d panels" % (len(rects), panels))
    for line in log.splitlines():
        if "Uncaught" in line:
            failures.append("JavaScript error: " + line.strip())

    shot = os.path.join(work, "page.png")
    if os.path.exists(shot):
        os.remove(shot)
    run_browser(browser, ["--screenshot=" + shot], page, work)
    if not os.path.exists(shot):
        failures.append("no screenshot written")
    else:
        width, height, rows, bpp = read_png(shot)
        for n, (x, y, w, h) in enumerate(rects):
            if x < 0 or y < 0 or x + w > width or y + h > height:
                failures.append("panel %d at %d,%d %dx%d is outside the %dx%d screenshot" % (n, x, y, w, h, width, height))
                continue
            ink = 0
            for row in rows[y:y + h]:
                for i in range(x, x + w):
                    r, g, b = row[i * bpp], row[i * bpp + 1], row[i * bpp + 2]
                    if abs(r - INK[0]) + abs(g - INK[1]) + abs(b - INK[2]) < 60:
                        ink += 1
            if ink < MIN_INK_PIXELS:
                failures.append("panel %d (%d,%d %dx%d) has %d figure pixels, fewer than %d"
                                % (n, x, y, w, h, ink, MIN_INK_PIXELS))
            else:
                print("chromium_check: panel %d: %d figure pixels" % (n, ink))

    if failures:
        for f in failures:
            print("chromium_check: FAILED: " + f)
        return 1
    print("chromium_check: ok, %d panels drawn without errors (%s)" % (panels, browser))
    return 0


if __name__ == "__main__":
    sys.exit(main())
