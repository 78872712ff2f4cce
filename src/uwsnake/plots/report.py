"""A shareable, self-contained HTML report of a run directory.

:func:`write_report` writes ONE HTML file that opens offline and fetches nothing: the
scenario's name and description, the run's settings, the metrics (each with its unit and
meaning, :mod:`uwsnake.analysis.descriptions`; for an L1 run the two tracking errors side by
side) and parameters (with units), the figures of
:func:`uwsnake.plots.figures.standard_figures` (the run directory's own PNG where it has one;
plus any other PNG figure in it) embedded as base64 ``data:`` URIs, each captioned in words
with units (:mod:`uwsnake.plots.captions`), and the scenario TOML as run. A
Content-Security-Policy ``<meta>`` tag forbids the page any network access or script.
"""

from __future__ import annotations

import base64
import html
import io
import math
import os
from datetime import UTC, datetime
from pathlib import Path

from uwsnake.analysis.descriptions import METRIC_DESCRIPTIONS, describe
from uwsnake.io import atomic_write
from uwsnake.io.load import load_run, load_summary
from uwsnake.io.png import DPI
from uwsnake.params import PARAMETER_UNITS as SNAKE_PARAMETER_UNITS
from uwsnake.params import unit_text
from uwsnake.plots.captions import FIGURE_TITLES, figure_caption
from uwsnake.plots.figures import standard_figures

__all__ = ["METRIC_UNITS", "PARAMETER_UNITS", "render_report", "write_report"]

#: Units of the metrics in ``summary.json``, from
#: :data:`uwsnake.analysis.descriptions.METRIC_DESCRIPTIONS` (numbered families such as
#: ``window{k}_settling_time`` are found by :func:`~uwsnake.analysis.descriptions.describe`).
METRIC_UNITS = {
    name: description.unit for name, description in METRIC_DESCRIPTIONS.items() if "{" not in name
}

#: The two tracking errors of an L1 run, shown side by side above the metrics table.
_TRACKING_PAIR = ("rms_y_minus_y_id", "rms_tracking_error")

#: Units of the :class:`~uwsnake.params.SnakeParams` fields (SI), from the coefficient table
#: (:data:`uwsnake.params.PARAMETER_UNITS`), with superscript powers.
PARAMETER_UNITS = {
    name: "" if unit == "-" else unit_text(unit) for name, unit in SNAKE_PARAMETER_UNITS.items()
}

_CSP = "default-src 'none'; img-src data:; style-src 'unsafe-inline'; base-uri 'none'"

_STYLE = """
body { font-family: system-ui, -apple-system, "Segoe UI", Helvetica, Arial, sans-serif;
       margin: 0 auto; max-width: 960px; padding: 1.5em; color: #222; line-height: 1.45; }
h1 { margin-bottom: 0.1em; font-size: 1.7em; }
h2 { border-bottom: 1px solid #ccc; padding-bottom: 0.2em; margin-top: 1.8em; }
.description { color: #555; margin-top: 0; }
table { border-collapse: collapse; margin: 0.5em 0; font-size: 0.95em; }
th, td { border: 1px solid #ddd; padding: 0.25em 0.7em; text-align: left; vertical-align: top; }
th { background: #f4f4f4; }
td.num { text-align: right; font-family: ui-monospace, Menlo, Consolas, monospace; }
td.note { color: #666; font-size: 0.9em; }
figure { margin: 1.2em 0; }
figure img { max-width: 100%; height: auto; border: 1px solid #eee; }
figcaption { color: #555; font-size: 0.9em; }
pre { background: #f6f8fa; border: 1px solid #e1e4e8; padding: 0.8em; overflow-x: auto; }
.warning { background: #fff3cd; border: 1px solid #e0c36a; padding: 0.6em 0.9em; }
nav a { margin-right: 1em; }
footer { margin-top: 2.5em; color: #888; font-size: 0.85em; }
"""


def _esc(value: object) -> str:
    return html.escape(str(value), quote=True)


def _number(value: object) -> str:
    if value is None:
        return "\u2014"
    if isinstance(value, bool):
        return str(value).lower()
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        return f"{value:.6g}" if math.isfinite(value) else str(value)
    if isinstance(value, list | tuple):
        return "(" + ", ".join(_number(v) for v in value) + ")"
    return str(value)


def _table(header: list[str], rows: list[list[tuple[str, str]]], table_id: str) -> str:
    """An HTML table; each cell is ``(css class, already-escaped html)``."""
    head = "".join(f"<th>{_esc(h)}</th>" for h in header)
    body = "\n".join(
        "<tr>"
        + "".join(f'<td class="{c}">{v}</td>' if c else f"<td>{v}</td>" for c, v in r)
        + "</tr>"
        for r in rows
    )
    return (
        f'<table id="{table_id}">\n<thead><tr>{head}</tr></thead>\n'
        f"<tbody>\n{body}\n</tbody></table>"
    )


def _metrics_table(metrics: dict) -> str:
    rows = []
    ideal = _TRACKING_PAIR[0] in metrics  # the run has the ideal signals of eq. (12)
    for name, value in metrics.items():
        description = describe(name)
        unit = "" if description is None else description.unit
        meaning = "" if description is None else description.text(ideal=ideal)
        rows.append(
            [
                ("", f"<code>{_esc(name)}</code>"),
                ("num", _esc(_number(value))),
                ("", _esc(unit)),
                ("note", _esc(meaning)),
            ]
        )
    return _table(["metric", "value", "unit", "meaning"], rows, "metrics")


def _tracking_pair(metrics: dict) -> str:
    """For an L1 run with the ideal signals: the two tracking errors, each with its meaning."""
    if not all(name in metrics for name in _TRACKING_PAIR):
        return ""
    items = "\n".join(
        f'<li id="tracking-{_esc(name)}"><code>{_esc(name)}</code> = '
        f"<strong>{_esc(_number(metrics[name]))} {_esc(METRIC_DESCRIPTIONS[name].unit)}</strong>"
        f": {_esc(METRIC_DESCRIPTIONS[name].text())}</li>"
        for name in _TRACKING_PAIR
    )
    return (
        '<div id="tracking-pair"><p>Two tracking errors of this L1 run, after the transient:'
        f"</p>\n<ul>\n{items}\n</ul></div>"
    )


def _parameters_table(parameters: dict) -> str:
    derived = set(parameters.get("derived") or ())
    rows = [
        [
            ("", f"<code>{_esc(name)}</code>"),
            ("num", _esc(_number(value))),
            ("", _esc(PARAMETER_UNITS.get(name, ""))),
            ("note", "derived" if name in derived else ""),
        ]
        for name, value in parameters.items()
        if name != "derived"
    ]
    return _table(["parameter", "value", "unit", "note"], rows, "parameters")


def _run_table(summary: dict, run_dir: Path) -> str:
    entries = [
        ("run directory", run_dir.name, ""),
        ("seed", summary.get("seed"), ""),
        ("sample time", summary.get("sample_time"), "s"),
        ("duration", summary.get("duration"), "s"),
        ("integrator", summary.get("integrator"), ""),
        ("substeps", summary.get("substeps"), ""),
        ("diverged", summary.get("diverged"), ""),
        ("uwsnake version", summary.get("uwsnake_version"), ""),
    ]
    rows = [
        [("", _esc(label)), ("num", _esc(_number(value))), ("", _esc(unit))]
        for label, value, unit in entries
    ]
    return _table(["setting", "value", "unit"], rows, "run")


def _png_data_uri(data: bytes) -> str:
    return "data:image/png;base64," + base64.b64encode(data).decode("ascii")


def _figures(run_dir: Path) -> list[tuple[str, str, bytes]]:
    """``(name, title, png bytes)``: the standard figures, then the run's other PNGs.

    A standard figure is the run directory's own PNG of that name where there is one (what
    the run wrote, e.g. a direction run's heading with its running mean), else drawn from the
    run's data (a run written with ``--no-plots``, or by an older uwsnake).
    """
    result = load_run(run_dir)
    figures = []
    for name, figure in standard_figures(result).items():
        file = run_dir / f"{name}.png"
        data = file.read_bytes() if file.is_file() else b""
        if not data.startswith(b"\x89PNG\r\n\x1a\n"):
            buffer = io.BytesIO()
            figure.savefig(buffer, format="png", dpi=DPI)
            data = buffer.getvalue()
        figures.append((name, FIGURE_TITLES.get(name, name), data))
    standard = {name for name, _, _ in figures}
    for file in sorted(run_dir.glob("*.png")):
        if file.stem not in standard and not file.name.startswith("."):
            data = file.read_bytes()
            if data.startswith(b"\x89PNG\r\n\x1a\n"):
                title = FIGURE_TITLES.get(file.stem, file.stem.replace("_", " "))
                figures.append((file.stem, title, data))
    return figures


def render_report(run_dir: str | os.PathLike) -> str:
    """Return the report of the run directory ``run_dir`` as one self-contained HTML string.

    Parameters
    ----------
    run_dir : str or PathLike
        A directory written by :func:`uwsnake.io.rundir.write_run`.

    Returns
    -------
    str
        The HTML document.

    Raises
    ------
    ValueError
        If the directory, ``summary.json`` or ``timeseries.csv`` is missing or invalid
        (:class:`uwsnake.io.load.RunDirectoryError`, naming the file).
    """
    directory = Path(run_dir)
    summary = load_summary(directory)
    figures = _figures(directory)
    name = summary.get("scenario") or directory.name
    description = summary.get("description") or ""
    toml_file = directory / "scenario.toml"
    if toml_file.is_file():
        toml_html = f'<pre id="scenario-toml">{_esc(toml_file.read_text(encoding="utf-8"))}</pre>'
    else:
        toml_html = "<p>No <code>scenario.toml</code> was written for this run.</p>"
    warning = ""
    if summary.get("diverged"):
        warning = (
            '<p class="warning"><strong>The simulation diverged</strong>; the figures and '
            "metrics cover the samples up to the divergence.</p>"
        )
    figure_html = "\n".join(
        f'<figure id="figure-{_esc(key)}">\n'
        f'<img src="{_png_data_uri(data)}" alt="{_esc(title)}">\n'
        f"<figcaption><strong>{_esc(title)}.</strong> {_esc(figure_caption(key))}"
        "</figcaption>\n</figure>"
        for key, title, data in figures
    )
    created = datetime.now(UTC).strftime("%Y-%m-%d %H:%M UTC")
    return f"""<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<meta http-equiv="Content-Security-Policy" content="{_CSP}">
<meta name="viewport" content="width=device-width, initial-scale=1">
<meta name="generator" content="uwsnake {_esc(summary.get("uwsnake_version") or "")}">
<title>uwsnake run: {_esc(name)}</title>
<style>{_STYLE}</style>
</head>
<body>
<header>
<h1 id="scenario-name">{_esc(name)}</h1>
<p class="description" id="scenario-description">{_esc(description)}</p>
<nav><a href="#section-run">Run</a><a href="#section-metrics">Metrics</a>
<a href="#section-figures">Figures</a><a href="#section-parameters">Parameters</a>
<a href="#section-scenario">Scenario</a></nav>
</header>
{warning}
<section id="section-run"><h2>Run</h2>
{_run_table(summary, directory)}
</section>
<section id="section-metrics"><h2>Metrics</h2>
{_tracking_pair(summary.get("metrics") or {})}
{_metrics_table(summary.get("metrics") or {})}
</section>
<section id="section-figures"><h2>Figures</h2>
{figure_html}
</section>
<section id="section-parameters"><h2>Parameters</h2>
{_parameters_table(summary.get("parameters") or {})}
</section>
<section id="section-scenario"><h2>Scenario as run</h2>
{toml_html}
</section>
<footer>Written by uwsnake {_esc(summary.get("uwsnake_version") or "")} on {created}.</footer>
</body>
</html>
"""


def write_report(run_dir: str | os.PathLike, out_path: str | os.PathLike | None = None) -> Path:
    """Write the self-contained HTML report of a run directory, atomically.

    Parameters
    ----------
    run_dir : str or PathLike
        A directory written by :func:`uwsnake.io.rundir.write_run`.
    out_path : str or PathLike, optional
        Target file (default ``RUN_DIR/report.html``).

    Returns
    -------
    Path
        The HTML report, at ``out_path`` or ``RUN_DIR/report.html``.

    Raises
    ------
    ValueError
        If the run directory is missing or incomplete, or the target cannot be written; the
        message names the path.
    """
    load_summary(run_dir)  # a missing or incomplete run directory is named first
    path = Path(run_dir) / "report.html" if out_path is None else Path(out_path)
    if path.is_dir():
        raise ValueError(f"cannot write report {str(path)!r}: it is a directory")
    if not path.parent.is_dir():
        raise ValueError(
            f"cannot write report {str(path)!r}: {str(path.parent)!r} is no directory"
        )
    if not os.access(path.parent, os.W_OK | os.X_OK):
        raise ValueError(
            f"cannot write report {str(path)!r}: {str(path.parent)!r} is not writable"
        )
    document = render_report(run_dir)
    try:
        with atomic_write(path) as handle:
            handle.write(document)  # atomic_write leaves it 0644: a file to share
    except OSError as error:
        raise ValueError(f"cannot write report {str(path)!r}: {error}") from error
    return path
