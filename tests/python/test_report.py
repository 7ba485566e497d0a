"""The main job's HTML report (`halfcar --report`), rendered by a real browser: Debian's chromium,
headless, at a 1400 px wide window, for each vehicle (the paper's and the honest one's page). The page's own check (a short inline script) writes into
#render-check whether every SVG got a non-empty box and no table is clipped; the DOM chromium
dumps after loading it must say it passed, hold a row for every run in every table, every plot
with every loop that has a linear model in its legend, and chromium's console must show no script
error. tests/run.sh checks that chromium is installed before anything runs."""

from __future__ import annotations

import json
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
        # (run, [cell texts]) of every row with a run, in page order.
        self.row_cells: list[tuple[str, list[str]]] = []
        self.headers: list[list[str]] = []

    def handle_starttag(self, tag, attrs):
        attrs = dict(attrs)
        if tag == "tr" and "data-run" in attrs:
            self.rows.append(attrs["data-run"])
            self.row_cells.append((attrs["data-run"], []))
        if tag == "thead":
            self.headers.append([])
        if tag in ("td", "th") and "tr" in self.stack:
            if "thead" in self.stack and self.headers:
                self.headers[-1].append("")
            elif "tbody" in self.stack and self.row_cells:
                self.row_cells[-1][1].append("")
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
        if self.stack and self.stack[-1] in ("td", "th", "br") and "tr" in self.stack:
            if "thead" in self.stack and self.headers and self.headers[-1]:
                self.headers[-1][-1] += data
            elif "tbody" in self.stack and self.row_cells and self.row_cells[-1][1]:
                self.row_cells[-1][1][-1] += " " + data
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


# The paper's own figures (its text and Table IV; docs/REPRODUCTION.md): Fig. 3's open-loop peak
# displacement, m, and Table IV's RMSE of x_b (m) and phi (rad), units assumed.
PAPER_PEAK_X_B = {"open loop": 0.07}
PAPER_TABLE_IV = {"DecentralizedHinf": (8.4467e-11, 2.498e-11), "UKF_STC": (28.701e-11, 77.269e-11)}


def numbers(text: str) -> list[float]:
    return [float(x) for x in re.findall(r"[-+]?\d+(?:\.\d+)?(?:e[-+]?\d+)?", text)]


def test_the_bump_table_shows_the_papers_claims_beside_ours(rendered, written, request):
    """The first table (the bump, like Tables III/IV) has the paper's claim for every run it speaks
    of, its Table IV numbers as printed, and our figure over the paper's computed from table.json."""
    _, page, _ = rendered
    header = page.headers[0]
    paper_columns = [i for i, h in enumerate(header) if h.startswith("the paper")]
    ratio = header.index("ours / the paper")
    assert len(paper_columns) == 3, header
    folder = written / "physical" if request.node.callspec.params["rendered"] == "report_physical.html" else written
    table = {r["run"]: r for r in json.loads((folder / "table.json").read_text())["runs"]}
    first = page.row_cells[:len(table)]
    assert [run for run, _ in first] == list(table)
    for run, cells in first:
        assert len(cells) == len(header), (run, cells)
        claim = " ".join(cells[i] for i in paper_columns)
        if run in ("LQR", "Skyhook"):
            assert "not in the paper" in claim
            continue
        assert claim.strip(), run
        if run in PAPER_PEAK_X_B:
            assert "7 cm" in claim
            (value,) = [v for v in numbers(cells[ratio])]
            assert value == pytest.approx(table[run]["peak_x_b"] / PAPER_PEAK_X_B[run], rel=1e-3)
        if run in PAPER_TABLE_IV:
            x_b, phi = PAPER_TABLE_IV[run]
            printed = numbers(cells[header.index("the paper: Table IV RMS x_b / phi (units assumed)")])
            assert printed == [x_b, phi], (run, printed)
            ours = numbers(cells[ratio])
            assert ours == pytest.approx([table[run]["rms_x_b"] / x_b, table[run]["rms_phi"] / phi], rel=1e-3)
