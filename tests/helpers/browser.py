"""A headless Chromium driven by Selenium, and a reader of what its pages show, shadow DOMs
included (TensorBoard's HPARAMS and CUSTOM SCALARS tabs are Polymer components).

The browser and its driver are the system's (Debian: ``apt-get install chromium
chromium-driver``), named to Selenium by path, so Selenium Manager never downloads one.

Example, where ``missing()`` is None (it returns ``['hi']``)::

    with headless() as driver:
        driver.get("data:text/html,<p>hi</p>")
        deep_texts(driver, "p")
"""

from __future__ import annotations

import shutil
import time
from contextlib import contextmanager

BROWSERS = ("chromium", "chromium-browser", "google-chrome")
# Every element matching a CSS selector under a root, through every shadow root below it.
DEEP_FIND = """
const [selector, root] = arguments;
const out = [];
function walk(node) {
  out.push(...node.querySelectorAll(selector));
  for (const el of node.querySelectorAll('*')) if (el.shadowRoot) walk(el.shadowRoot);
}
if (root && root.shadowRoot) walk(root.shadowRoot);  // its own tree, then its light DOM
walk(root || document);
return out;
"""


def browser_path() -> str | None:
    return next((p for p in map(shutil.which, BROWSERS) if p), None)


def missing() -> str | None:
    """Why no headless browser can run here, or None where one can."""
    try:
        import selenium  # noqa: F401
    except ImportError:
        return "selenium is not installed (pip install selenium; it is in the dev extra)"
    if browser_path() is None:
        return f"no browser on PATH ({', '.join(BROWSERS)}; Debian: apt-get install chromium)"
    if shutil.which("chromedriver") is None:
        return "no chromedriver on PATH (Debian: apt-get install chromium-driver)"
    return None


@contextmanager
def headless(width: int = 1400, height: int = 1000, scale: float = 1.0):
    """A headless Chromium of ``width`` x ``height`` CSS pixels, each ``scale`` device pixels
    (a screenshot's size), quit on leaving."""
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    options = webdriver.ChromeOptions()
    options.binary_location = browser_path()
    # --no-sandbox: CI runs as root, where Chromium's sandbox refuses to start
    for arg in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage",
                "--hide-scrollbars", f"--window-size={width},{height}", f"--force-device-scale-factor={scale}"):
        options.add_argument(arg)
    driver = webdriver.Chrome(service=Service(shutil.which("chromedriver")), options=options)
    try:
        yield driver
    finally:
        driver.quit()


def deep_find(driver, selector: str, root=None) -> list:
    """The elements matching ``selector`` under ``root`` (the page where None), in document order
    within each tree, through shadow roots."""
    return driver.execute_script(DEEP_FIND, selector, root)


def deep_texts(driver, selector: str, root=None) -> list[str]:
    """The text of each element ``deep_find`` finds, stripped (its light DOM's, as rendered in it)."""
    return [driver.execute_script("return arguments[0].textContent", e).strip()
            for e in deep_find(driver, selector, root)]


def wait_for(condition, timeout: float, what: str, poll: float = 0.25):
    """Call ``condition()`` until it returns something true, and return that; after ``timeout``
    seconds raise AssertionError naming ``what`` and the last value.

    >>> wait_for(lambda: 3, 1, "three")
    3
    """
    end, value = time.monotonic() + timeout, None
    while True:
        try:
            value = condition()
        except Exception as e:  # a page still rendering: an element gone between two calls
            value = e
        if value and not isinstance(value, Exception):
            return value
        if time.monotonic() > end:
            raise AssertionError(f"{what}: not shown within {timeout:.0f} s (last: {value!r})")
        time.sleep(poll)
