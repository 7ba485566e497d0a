"""The main job's HTML report (`halfcar --report`), rendered by a real browser: Debian's chromium,
headless, at a 1400 px wide window, for each vehicle (the paper's and the honest one's page). The page's own check (a short inline script) writes into
#render-check whether every SVG got a non-empty box and no table is clipped; the DOM chromium
dumps after loading it must say it passed, hold a row for every run in every table, every plot
with every loop that has a linear model in its legend, and chromium's console must show no script
error. tests/run.sh checks that chromium is installed before anything runs."""

from __future__ import annotations

import re
import shutil
import subprocess
from html.parser import HTMLParser

import pytest

from support.controllers import ALL_CONTROLLERS, BASELINE_CONTROLLERS
from support.main_job import run_binary

CLASSES = ["A", "C"]
# Sampled-data: no continuous-time linear model, so no transmissibility curve.
NO_LINEAR_MODEL = {"UKF_STC"}
# The bump's x_b, phi, u1, u2; the road heights and the a_b, F_dyn,f, s_f traces of one class;
# the transmissibility of a_b, x_b, F_dyn,f, F_dyn,r, s_f.
FIGURES = 4 + 4 + 5


class Page(HTMLParser):
    """The rows, SVG titles and legends, and the render check of a dumped DOM."""

    def __init__(self):
        super().__init__()
        self.rows: list[str] = []
        self.svgs: list[dict] = []
        self.stack: list[str] = []
        self.check: dict | None = None
        self.in_check = False
        self.check_text = ""
        self.scripts_with_src = 0

    def handle_starttag(self, tag, attrs):
        attrs = dict(attrs)
        if tag == "tr" and "data-run" in attrs:
            self.rows.append(attrs["data-run"])
        if tag == "svg":
            self.svgs.append({"texts": [], "title": None})
        if tag == "script" and "src" in attrs:
            self.scripts_with_src += 1
        if attrs.get("id") == "render-check":
            self.check = attrs
            self.in_check = True
        self.stack.append(tag)

    def handle_endtag(self, tag):
        while self.stack and self.stack.pop() != tag:
            pass
        if tag == "p":
            self.in_check = False

    def handle_data(self, data):
        if self.in_check:
            self.check_text += data
        if self.svgs and "svg" in self.stack and self.stack[-1] in ("text", "title"):
            self.svgs[-1]["texts"].append(data.strip())


@pytest.fixture(scope="module")
def written(tmp_path_factory):
    """The main job with both vehicles (its default): report.html and report_physical.html."""
    out = tmp_path_factory.mktemp("report")
    run_binary("--no-plots", "--out", str(out), "--report", str(out / "report.html"), "--road-classes",
               ",".join(CLASSES), "--road-time", "4", "--road-warmup", "1")
    return out


@pytest.fixture(scope="module", params=["report.html", "report_physical.html"])
def rendered(written, request):
    chromium = shutil.which("chromium")
    assert chromium, "chromium is not installed: apt-get install chromium (tests/run.sh checks this)"
    report = written / request.param
    text = report.read_text()
    result = subprocess.run(
        [chromium, "--headless", "--no-sandbox", "--disable-gpu", "--window-size=1400,1000", "--enable-logging=stderr",
         "--v=0", "--dump-dom", report.as_uri()],
        capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr[-2000:]
    page = Page()
    page.feed(result.stdout)
    return text, page, result.stderr


def test_the_page_is_self_contained(rendered):
    text, page, _ = rendered
    assert page.scripts_with_src == 0
    # No resource from anywhere: the only URL is the SVG namespace.
    urls = set(re.findall(r"(?:src|href)\s*=\s*\"([^\"]+)\"", text))
    assert not urls, urls
    assert set(re.findall(r"https?://[^\s\"<]+", text)) == {"http://www.w3.org/2000/svg"}


def test_chromium_lays_out_every_figure_and_table_and_reports_no_script_error(rendered):
    _, page, stderr = rendered
    assert page.check is not None, "no #render-check element"
    assert page.check_text.strip() == "render check passed", page.check_text
    assert int(page.check["data-svgs"]) == len(page.svgs) == FIGURES
    # The bump's two tables and one table per road class.
    assert int(page.check["data-tables"]) == 2 + len(CLASSES)
    errors = [line for line in stderr.splitlines() if "CONSOLE" in line or "Uncaught" in line]
    assert not errors, errors


def test_every_run_has_a_row_in_every_table(rendered):
    _, page, _ = rendered
    runs = ["open loop"] + ALL_CONTROLLERS + BASELINE_CONTROLLERS
    for run in runs:
        assert page.rows.count(run) == 2 + len(CLASSES), (run, page.rows.count(run))
    assert set(page.rows) == set(runs)


def test_every_plot_has_its_data_and_every_loop_in_its_legend(rendered):
    text, page, _ = rendered
    assert "no data" not in text
    runs = ["open loop"] + ALL_CONTROLLERS + BASELINE_CONTROLLERS
    for svg in page.svgs:
        title = svg["texts"][0]
        legend = set(svg["texts"])
        if title.startswith("Transmissibility"):
            expected = set(runs) - NO_LINEAR_MODEL
            assert expected <= legend and not (NO_LINEAR_MODEL & legend), (title, legend)
        elif "(t)" in title:
            assert set(runs) <= legend, (title, set(runs) - legend)
    for name in NO_LINEAR_MODEL:
        assert f"No frequency response for {name}" in text
