"""A real TensorBoard server on a log directory, and what its TIME SERIES, CUSTOM SCALARS and
HPARAMS tabs show in a headless Chromium (tests/helpers/browser.py), read from the page's DOM by
visible text and TensorBoard's own element names.

Also the README's screenshots of a log directory's TIME SERIES and HPARAMS tabs:

    python -m tests.helpers.tensorboard_ui <logdir> docs/images
"""

from __future__ import annotations

import argparse
import os
import signal
import socket
import subprocess
import sys
import tempfile
import time
import urllib.request
from contextlib import contextmanager
from pathlib import Path

from tests.helpers.browser import deep_find, deep_texts, headless, wait_for

# The screenshots' windows in CSS pixels, drawn at 3/4 size: wide enough for HPARAMS' metric
# columns beside its settings, and TIME SERIES tall enough for the val/ group under train/'s cards.
SHOTS, SHOT_SCALE = {"timeseries": (1600, 1950), "hparams": (1600, 800)}, 0.75
TIMEOUT = 30  # seconds for a tab to render its cards (a cold server reads the event files first)


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@contextmanager
def tensorboard(logdir: Path, timeout: float = 60):
    """``tensorboard --logdir <logdir>`` on a free local port; yields its URL once it answers, and
    stops it (its data server with it: one process group) on leaving."""
    port = free_port()
    log = tempfile.TemporaryFile("w+")  # its output: why it died, where it did
    proc = subprocess.Popen([sys.executable, "-m", "tensorboard.main", "--logdir", str(logdir),
                             "--host", "127.0.0.1", "--port", str(port)],
                            stdout=log, stderr=subprocess.STDOUT, start_new_session=True)
    url = f"http://127.0.0.1:{port}/"
    try:
        def answers():
            if proc.poll() is not None:
                log.seek(0)
                raise AssertionError(f"tensorboard exited ({proc.returncode}): {log.read()[-2000:]}")
            try:
                with urllib.request.urlopen(url + "data/runs", timeout=2) as reply:
                    return reply.status == 200
            except OSError:
                return False
        end = time.monotonic() + timeout
        while not answers():
            if time.monotonic() > end:
                raise AssertionError(f"tensorboard on {logdir} did not answer on {url} within {timeout:.0f} s")
            time.sleep(0.25)
        yield url
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGTERM)
            try:
                proc.wait(10)
            except subprocess.TimeoutExpired:
                os.killpg(proc.pid, signal.SIGKILL)
                proc.wait()
        log.close()


# TIME SERIES: each tag group's title, whether it is open (TensorBoard's expand icon) and the tags
# of the cards rendered in it (cards render as they scroll into view), in page order.
TIME_SERIES_GROUPS = """
return [...document.querySelectorAll('metrics-card-groups .card-group')].map(g => ({
  title: g.querySelector('.group-title').textContent.trim(),
  open: g.querySelector('.group-toolbar mat-icon').getAttribute('data-mat-icon-name').startsWith('expand_less'),
  tags: [...g.querySelectorAll('scalar-card .heading .tag')].map(e => e.getAttribute('title')),
  first_card: (g.querySelector('scalar-card') || {textContent: ''}).textContent,
}));
"""


def time_series(driver, url: str, run: str) -> list[dict]:
    """TIME SERIES' tag groups (``title``, ``open``, ``tags``), once the first card has drawn
    ``run``'s data (its name in the card's data table)."""
    driver.get(url + "#timeseries")
    groups = wait_for(lambda: (g := driver.execute_script(TIME_SERIES_GROUPS)) and run in g[0]["first_card"] and g,
                      TIMEOUT, f"TIME SERIES cards with {run}'s data")
    return [{k: g[k] for k in ("title", "open", "tags")} for g in groups]


def custom_scalars(driver, url: str) -> dict[str, dict[str, list[str]]]:
    """CUSTOM SCALARS' charts, ``{category: {chart title: ["<tag> (<run>)", ...]}}`` (its
    "Matches" list)."""
    driver.get(url + "#custom_scalars")

    def charts():
        out = {}
        for section in deep_find(driver, "tf-category-paginated-view"):
            (category,) = deep_texts(driver, ".category-name", section) or [""]
            for card in deep_find(driver, "tf-custom-scalar-multi-line-chart-card", section):
                (title,) = deep_texts(driver, ".heading-label.name", card)
                entries = deep_texts(driver, ".match-list-entry", card)  # "<symbol> <tag> (<run>)"
                out.setdefault(category, {})[title] = [" ".join(e.split()[1:]) for e in entries]
        return out if out and all(all(c.values()) for c in out.values()) else None
    return wait_for(charts, TIMEOUT, "CUSTOM SCALARS charts with their matches")


# The HPARAMS table's rows as shown: each row's cells, through the grid's slots, in column order.
GRID_ROWS = """
return [...arguments[0].shadowRoot.querySelectorAll('tbody#items tr')].filter(tr => !tr.hidden).map(tr =>
  [...tr.querySelectorAll('td')].map(td => {
    const content = td.querySelector('slot') && td.querySelector('slot').assignedElements()[0];
    return content ? content.textContent.trim() : '';
  }));
"""


def hparams(driver, url: str, sessions: int) -> dict:
    """HPARAMS' table view once it lists ``sessions`` rows: ``headers`` (the columns shown),
    ``rows`` ({Trial ID: {column: text}}) and ``hparams`` (every hyperparameter the left pane
    offers, shown or not)."""
    driver.get(url + "#hparams")

    def table():
        grids = deep_find(driver, "vaadin-grid#sessionGroupsTable")
        rows = [r for r in driver.execute_script(GRID_ROWS, grids[0]) if r and r[0]] if grids else []
        return rows if len(rows) == sessions else None
    rows = wait_for(table, TIMEOUT, f"HPARAMS table with {sessions} rows")
    headers = deep_texts(driver, ".table-header.table-cell")
    return {"headers": headers, "rows": {r[0]: dict(zip(headers, r)) for r in rows},
            "hparams": deep_texts(driver, "paper-checkbox.hparam-checkbox")}


def settled_screenshot(driver, timeout: float = TIMEOUT) -> bytes:
    """The page's PNG once two taken a second apart are the same: the charts are drawn in a
    worker after their data comes, so the page's DOM cannot say when they are done."""
    end, last = time.monotonic() + timeout, driver.get_screenshot_as_png()
    while time.monotonic() < end:
        time.sleep(1)
        shot = driver.get_screenshot_as_png()
        if shot == last:
            return shot
        last = shot
    raise AssertionError(f"the page kept changing for {timeout:.0f} s: no settled screenshot")


def screenshots(logdir: Path, out: Path, run: str, sessions: int) -> list[Path]:
    """``tensorboard_timeseries.png`` and ``tensorboard_hparams.png`` of ``logdir`` in ``out``
    (windows of ``SHOTS`` CSS pixels at ``SHOT_SCALE``; each written to a temporary name and
    renamed when complete)."""
    out.mkdir(parents=True, exist_ok=True)
    written = []
    with tensorboard(logdir) as url, headless(scale=SHOT_SCALE) as driver:
        for name, show in (("timeseries", lambda: time_series(driver, url, run)),
                           ("hparams", lambda: hparams(driver, url, sessions))):
            driver.set_window_size(*SHOTS[name])
            show()
            for close in driver.find_elements("css selector", "button[aria-label='Close side pane']"):
                close.click()  # TIME SERIES' settings pane: the cards take its place
            target = out / f"tensorboard_{name}.png"
            tmp = target.with_suffix(".tmp.png")
            tmp.write_bytes(settled_screenshot(driver))
            os.replace(tmp, target)
            written.append(target)
    return written


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("logdir", type=Path)
    parser.add_argument("out", type=Path, nargs="?", default=Path("docs/images"))
    parser.add_argument("--run", default="tensorboard", help="text of a run name to wait for in TIME SERIES")
    parser.add_argument("--sessions", type=int, required=True, help="HPARAMS rows to wait for")
    args = parser.parse_args(argv)
    for path in screenshots(args.logdir, args.out, args.run, args.sessions):
        print(f"{path}: {path.stat().st_size / 1024:.0f} KB")


if __name__ == "__main__":
    main()
