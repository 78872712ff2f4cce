"""Tests of the self-contained HTML report (``uwsnake.plots.report``), including a real browser."""

from __future__ import annotations

import argparse
import base64
import html.parser
import json
import os
import re
import shutil
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import pytest  # noqa: E402
from PIL import Image  # noqa: E402

from uwsnake.analysis.descriptions import (  # noqa: E402
    METRIC_DESCRIPTIONS,
    describe,
    metrics_markdown,
    summary_lines,
)
from uwsnake.cli.report import add_parser as add_cli  # noqa: E402
from uwsnake.experiments import load_scenario, run_scenario  # noqa: E402
from uwsnake.io.manifest import write_manifest  # noqa: E402
from uwsnake.io.rundir import write_run  # noqa: E402
from uwsnake.plots.report import render_report, write_report  # noqa: E402

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
N_STANDARD_FIGURES = 5
CHROMIUM_FLAGS = (
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
)


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory) -> Path:
    scenario = load_scenario("pd-lateral-undulation").with_overrides(["duration=3"])
    out = tmp_path_factory.mktemp("run")
    write_run(run_scenario(scenario), out, scenario=scenario, plots=False)
    return out


@pytest.fixture(scope="module")
def report(run_dir) -> Path:
    return write_report(run_dir)


class _Tags(html.parser.HTMLParser):
    """Collect every start tag with its attributes."""

    def __init__(self) -> None:
        super().__init__()
        self.tags: list[tuple[str, dict[str, str | None]]] = []

    def handle_starttag(self, tag, attrs):
        self.tags.append((tag, dict(attrs)))


def _tags(text: str) -> list[tuple[str, dict[str, str | None]]]:
    parser = _Tags()
    parser.feed(text)
    return parser.tags


def _metric_cells(text: str) -> dict[str, str]:
    table = re.search(r'<table id="metrics">(.*?)</table>', text, re.S).group(1)
    rows = re.findall(r"<tr><td><code>([^<]+)</code></td><td[^>]*>([^<]*)</td>", table)
    return dict(rows)


# -- content ---------------------------------------------------------------------------------


@pytest.mark.slow
def test_report_is_self_contained(report):
    text = report.read_text(encoding="utf-8")
    tags = _tags(text)
    images = [attrs for tag, attrs in tags if tag == "img"]
    assert len(images) == N_STANDARD_FIGURES
    for attrs in images:
        src = attrs["src"]
        assert src.startswith("data:image/png;base64,"), src[:60]
        assert base64.b64decode(src.split(",", 1)[1], validate=True).startswith(PNG_MAGIC)
    for tag, attrs in tags:
        for name in ("src", "href", "data", "poster", "action", "srcset"):
            value = (attrs.get(name) or "").strip().lower()
            assert not value.startswith(("http:", "https:", "//", "file:")), (tag, name, value)
        if tag != "img" and "src" in attrs:
            pytest.fail(f"<{tag} src=...> in a self-contained page")
        assert tag not in ("script", "iframe", "object", "embed", "link"), tag
    assert not re.search(r"url\(\s*['\"]?(https?:|//)", text)
    assert not re.search(r"@import", text)
    assert "Content-Security-Policy" in text and "default-src 'none'" in text


def test_report_contains_summary_metrics_parameters_and_scenario(report, run_dir):
    text = report.read_text(encoding="utf-8")
    summary = json.loads((run_dir / "summary.json").read_text())
    cells = _metric_cells(text)
    assert set(cells) == set(summary["metrics"])
    for name, value in summary["metrics"].items():
        assert float(cells[name]) == pytest.approx(value, rel=1e-5, abs=1e-12), name
    assert re.search(r"<code>rms_tracking_error</code></td><td[^>]*>[^<]*</td><td>rad</td>", text)
    assert re.search(r"<code>mean_forward_speed</code></td><td[^>]*>[^<]*</td><td>m/s</td>", text)
    assert '<h1 id="scenario-name">pd-lateral-undulation</h1>' in text
    assert summary["description"].replace("'", "&#x27;") in text
    params = re.search(r'<table id="parameters">(.*?)</table>', text, re.S).group(1)
    assert '<code>n_links</code></td><td class="num">9</td>' in params
    assert '<code>link_length</code></td><td class="num">0.125</td><td>m</td>' in params
    toml = (run_dir / "scenario.toml").read_text()
    assert "name = &quot;pd-lateral-undulation&quot;" in text
    assert "duration = 3.0" in toml and "duration = 3.0" in text


@pytest.mark.slow
def test_extra_png_figures_are_embedded_and_diverged_runs_flagged(run_dir, tmp_path):
    copy = tmp_path / "run"
    shutil.copytree(run_dir, copy)
    Image.new("RGB", (40, 30), "teal").save(copy / "custom_plot.png")
    summary = json.loads((copy / "summary.json").read_text())
    summary["diverged"] = True
    (copy / "summary.json").write_text(json.dumps(summary))
    write_manifest(copy)  # a deliberate edit: list the changed files again
    text = render_report(copy)
    assert len([1 for tag, _ in _tags(text) if tag == "img"]) == N_STANDARD_FIGURES + 1
    assert 'id="figure-custom_plot"' in text
    assert "simulation diverged" in text


@pytest.mark.slow
def test_write_report_is_atomic_and_errors_name_the_path(run_dir, tmp_path, monkeypatch):
    out = tmp_path / "shared.html"
    assert write_report(run_dir, out) == out
    assert sorted(p.name for p in tmp_path.iterdir()) == ["shared.html"]
    assert not list(run_dir.glob(".*.tmp"))
    # a failure while rendering leaves the previous file and no temporary file
    import uwsnake.plots.report as report_module

    def broken(_run_dir):
        raise RuntimeError("boom")

    monkeypatch.setattr(report_module, "render_report", broken)
    before = out.read_bytes()
    with pytest.raises(RuntimeError, match="boom"):
        write_report(run_dir, out)
    assert out.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["shared.html"]
    monkeypatch.undo()
    with pytest.raises(ValueError, match="does not exist") as info:
        write_report(tmp_path / "no-run")
    assert "no-run" in str(info.value)
    with pytest.raises(ValueError, match="summary.json"):
        write_report(tmp_path, tmp_path / "r.html")
    with pytest.raises(ValueError, match="no directory") as info:
        write_report(run_dir, tmp_path / "missing" / "r.html")
    assert "missing" in str(info.value)


@pytest.mark.slow
def test_cli_writes_the_default_report(run_dir, capsys):
    parser = argparse.ArgumentParser()
    add_cli(parser.add_subparsers(dest="command", required=True))
    args = parser.parse_args(["report", str(run_dir)])
    assert args.func(args) == 0
    assert str((run_dir / "report.html").resolve()) in capsys.readouterr().out


# -- words: metric meanings and figure captions ---------------------------------------------

ROOT = Path(__file__).resolve().parents[2]
L1_FIGURES = ("ideal_deviation", "uncertainty_matched", "uncertainty_unmatched")


@pytest.fixture(scope="module")
def l1_run_dir(tmp_path_factory) -> Path:
    """A short paper Case 1 run (L1 with the ideal signals), figures written by the run."""
    from uwsnake.plots.figures import standard_figures

    scenario = load_scenario("paper-case1").with_overrides(["duration=3"])
    result = run_scenario(scenario)
    out = tmp_path_factory.mktemp("l1-run")
    write_run(result, out, scenario=scenario, figures=standard_figures(result))
    return out


def _captions(text: str) -> dict[str, str]:
    found = re.findall(
        r'<figure id="figure-([^"]+)">.*?<figcaption>(.*?)</figcaption>', text, re.S
    )
    return {key: html.unescape(re.sub(r"<[^>]+>", "", caption)) for key, caption in found}


@pytest.mark.slow
def test_captions_are_words_with_units(report, l1_run_dir):
    for text in (report.read_text(encoding="utf-8"), render_report(l1_run_dir)):
        captions = _captions(text)
        assert captions
        for key, caption in captions.items():
            assert re.search(r"\[(rad|N m|m|m/s|rad/s|s)\]", caption), (key, caption)
            assert f"{key}.png" not in caption and len(caption.split()) > 12, (key, caption)
    captions = _captions(render_report(l1_run_dir))
    assert set(L1_FIGURES) <= set(captions)
    assert (
        "[N m]" in captions["uncertainty_matched"]
        and "[rad/s]" in captions["uncertainty_unmatched"]
    )


@pytest.mark.slow
def test_l1_report_shows_both_tracking_errors_with_their_meaning(l1_run_dir, report):
    text, pd_text = render_report(l1_run_dir), report.read_text(encoding="utf-8")
    metrics = json.loads((l1_run_dir / "summary.json").read_text())["metrics"]
    pair = re.search(r'<div id="tracking-pair">(.*?)</div>', text, re.S).group(1)
    for name in ("rms_y_minus_y_id", "rms_tracking_error"):
        item = re.search(rf'<li id="tracking-{name}">(.*?)</li>', pair, re.S).group(1)
        value = float(re.search(r"<strong>([^ ]+) rad</strong>", item).group(1))
        assert value == pytest.approx(metrics[name], rel=1e-5)
        assert html.unescape(item).endswith(METRIC_DESCRIPTIONS[name].text())
    assert "designed lag of y_id" in METRIC_DESCRIPTIONS["rms_tracking_error"].text()
    assert metrics["rms_y_minus_y_id"] < 0.5 * metrics["rms_tracking_error"]  # the lag
    assert 'id="tracking-pair"' not in pd_text  # a PD run has no ideal response
    assert "designed lag" not in pd_text  # nor a word about its lag


def test_metrics_table_gives_unit_and_meaning_of_every_metric(l1_run_dir):
    text = render_report(l1_run_dir)
    table = re.search(r'<table id="metrics">(.*?)</table>', text, re.S).group(1)
    rows = re.findall(
        r"<tr><td><code>([^<]+)</code></td><td[^>]*>[^<]*</td><td>([^<]*)</td>"
        r'<td class="note">([^<]*)</td>',
        table,
    )
    metrics = json.loads((l1_run_dir / "summary.json").read_text())["metrics"]
    assert [name for name, _, _ in rows] == list(metrics)
    for name, unit, meaning in rows:
        assert (unit, html.unescape(meaning)) == (describe(name).unit, describe(name).text())


@pytest.mark.slow
def test_report_embeds_the_run_directorys_own_figures(l1_run_dir):
    text = render_report(l1_run_dir)
    for name in ("torques", *L1_FIGURES):
        figure = re.search(rf'<figure id="figure-{name}">\s*<img src="([^"]+)"', text).group(1)
        data = base64.b64decode(figure.split(",", 1)[1])
        assert data == (l1_run_dir / f"{name}.png").read_bytes(), name


def test_every_metric_has_a_description(l1_run_dir):
    import numpy as np

    from uwsnake import Result, SnakeParams
    from uwsnake.analysis.direction import los_metrics, window_metrics

    metrics = json.loads((l1_run_dir / "summary.json").read_text())["metrics"]
    assert {"rms_y_minus_y_id", "max_y_minus_y_id", "rms_u_minus_u_id"} <= set(metrics)
    params = SnakeParams.paper()
    n, t = params.n_links, np.arange(0.0, 20.0, 0.05)
    states = np.zeros((t.size, 2 * n + 4))
    states[:, n] = 0.1 * t  # swims along x
    refs = np.where(t < 10.0, 0.0, 0.3)
    result = Result(
        time=t,
        states=states,
        torques=np.zeros((t.size, n - 1)),
        joint_references=np.sin(t)[:, None] * np.ones(n - 1),
        heading_references=refs,
        signals={
            "cross_track_error": (0.5 * np.exp(-t))[:, None],
            "segment": np.where(t < 12.0, 0.0, 1.0)[:, None],
        },
        params=params,
        sample_time=0.05,
    )
    names = {
        *metrics,
        *window_metrics(result, [10.0], period=2.0),
        *los_metrics(result, period=2.0),
        *los_metrics(result, period=2.0, path_angle=None),
    }
    assert {"window1_settling_time", "waypoint1_time", "mean_speed"} <= names
    assert [name for name in sorted(names) if describe(name) is None] == []
    assert describe("window1x_mean_heading") is None and describe("no_such_metric") is None


def test_run_summary_lines_pair_the_tracking_errors():
    metrics = {"rms_tracking_error": 0.1254, "rms_y_minus_y_id": 0.02086, "energy": 3.0}
    lines = summary_lines(metrics)
    assert [line.split()[0] for line in lines] == ["rms_y_minus_y_id", "rms_tracking_error"]
    assert lines[0].startswith("rms_y_minus_y_id   = 0.02086 rad  rms(y - y_id)")
    assert lines[1].endswith("includes the designed lag of y_id behind the gait")
    # a run without the ideal signals (PD) is not told about y_id
    (line,) = summary_lines({"rms_tracking_error": 0.08})
    assert (
        line
        == "rms_tracking_error = 0.08 rad  rms(phi - phi_ref), all joints: gait tracking error"
    )
    assert summary_lines({"rms_torque": 0.5}) == ["rms_torque = 0.5 N m  rms of all joint torques"]


def test_docs_metric_table_is_the_description_table():
    text = (ROOT / "docs" / "results.md").read_text(encoding="utf-8")
    assert metrics_markdown() in text, "docs/results.md: paste metrics_markdown() again"


# -- a real browser ------------------------------------------------------------------------


def _browser_or_skip() -> tuple[str, str]:
    """Paths of chromium and chromedriver; skip (locally) or fail (under CI) without them."""
    chromium = shutil.which("chromium")
    if chromium is None and os.path.exists("/usr/bin/chromium"):
        chromium = "/usr/bin/chromium"
    driver = shutil.which("chromedriver")
    missing = []
    if not chromium:
        missing.append("chromium (apt-get install chromium)")
    if not driver:
        missing.append("chromedriver (apt-get install chromium-driver)")
    try:
        import selenium  # noqa: F401
    except ImportError:
        missing.append("selenium (pip install selenium)")
    if missing:
        reason = "browser test needs " + ", ".join(missing)
        if os.environ.get("CI", "").strip().lower() not in ("", "0", "false", "no"):
            pytest.fail(f"{reason}; CI is set, so this must not be skipped")
        pytest.skip(reason)
    return chromium, driver


@pytest.fixture(scope="module")
def browser(tmp_path_factory):
    chromium, driver_path = _browser_or_skip()
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    # with the driver's path given, Selenium Manager (which could go online) is not run
    options = webdriver.ChromeOptions()
    options.binary_location = chromium
    for flag in CHROMIUM_FLAGS:
        options.add_argument(flag)
    options.add_argument(f"--user-data-dir={tmp_path_factory.mktemp('chromium-profile')}")
    options.add_argument("--window-size=1100,1400")
    options.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    driver = webdriver.Chrome(service=Service(executable_path=driver_path), options=options)
    driver.set_page_load_timeout(30)
    try:
        yield driver
    finally:
        driver.quit()


def _load(browser, path: Path) -> list[dict]:
    """Open ``path`` from a file:// URL; return the console messages of the page."""
    browser.get_log("browser")  # drop what earlier pages logged
    browser.get(path.resolve().as_uri())
    browser.execute_script("return document.readyState")
    return browser.get_log("browser")


def test_report_in_a_headless_browser(browser, report, tmp_path):
    logs = _load(browser, report)
    errors = [entry for entry in logs if entry["level"] in ("SEVERE", "ERROR")]
    assert errors == [], errors
    assert browser.title == "uwsnake run: pd-lateral-undulation"
    sizes = browser.execute_script(
        "return Array.from(document.images, i => [i.complete, i.naturalWidth, i.naturalHeight]);"
    )
    assert len(sizes) == N_STANDARD_FIGURES
    assert all(complete and width > 0 and height > 0 for complete, width, height in sizes), sizes
    resources = browser.execute_script(
        "return performance.getEntriesByType('resource').map(e => e.name);"
    )
    assert [name for name in resources if not name.startswith("data:")] == []
    heading = browser.find_element("id", "scenario-name").text
    assert heading == "pd-lateral-undulation"
    height = browser.execute_script("return document.documentElement.scrollHeight;")
    browser.set_window_size(1100, min(int(height) + 200, 12000))  # the whole page
    shot = tmp_path / "report.png"
    browser.save_screenshot(str(shot))
    assert shot.read_bytes().startswith(PNG_MAGIC)
    keep = os.environ.get("UWSNAKE_SCREENSHOT_DIR")
    if keep:
        shutil.copy(shot, Path(keep) / "report.png")


def test_browser_console_errors_are_caught(browser, report, tmp_path):
    """Negative control: a page with an external reference and a script fails the checks."""
    text = report.read_text(encoding="utf-8")
    broken = text.replace(
        "</body>",
        '<img id="ext" src="http://127.0.0.1:9/x.png"><script>console.error("x")</script></body>',
    )
    bad = tmp_path / "bad.html"
    bad.write_text(broken, encoding="utf-8")
    logs = _load(browser, bad)
    messages = " ".join(entry["message"] for entry in logs if entry["level"] == "SEVERE")
    assert "Content Security Policy" in messages, logs  # the CSP blocks both, loudly
    width = browser.execute_script("return document.getElementById('ext').naturalWidth;")
    assert width == 0
