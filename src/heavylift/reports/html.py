"""``report.html``: one self-contained page per run folder, readable offline.

The page holds the run's summary table, the snapshot strip, the video and every other PNG of the
folder, each embedded as a ``data:`` URI, and the resolved scenario; it loads nothing from
anywhere (no scripts, fonts or style sheets from outside), so it can be mailed or archived alone.
"""

from __future__ import annotations

import base64
import html
import json
import math
from pathlib import Path
from typing import Any

from heavylift.scenario.run_folder import CONFIG_FILE
from heavylift.reports.summary_rows import ROWS_BY_KIND, row_labels, scenario_kind, support_label

__all__ = ["REPORT_FILE", "write_report", "report_html"]

REPORT_FILE = "report.html"
SUMMARY_FILE = "summary.json"
SNAPSHOTS_FILE = "snapshots.png"
VIDEO_FILE = "video.mp4"

#: Summary keys shown first, with their wording and format (the CLI's, :mod:`summary_rows`);
#: the rest follow with their raw key.
LABELS: dict[str, tuple[str, str]] = row_labels()

STYLE = """
body { font: 15px/1.45 system-ui, sans-serif; margin: 1.5em auto; max-width: 1320px; padding: 0 1em; color: #222; }
h1 { font-size: 1.5em; margin-bottom: 0.2em; } h2 { font-size: 1.15em; margin-top: 1.6em; }
table { border-collapse: collapse; }
td, th { padding: 0.15em 0.8em; border-bottom: 1px solid #e4e4e4; text-align: left; }
td.value { font-family: ui-monospace, monospace; text-align: right; }
.ok { color: #1a7f37; font-weight: 600; } .bad { color: #c62828; font-weight: 600; }
img, video { max-width: 100%; height: auto; border: 1px solid #ddd; }
figure { margin: 1em 0; } figcaption { color: #555; font-size: 0.9em; }
pre { background: #f6f6f6; padding: 0.8em; overflow-x: auto; font-size: 0.85em; }
.muted { color: #666; }
.warning { color: #a40000; }
.row { display: flex; flex-wrap: wrap; gap: 2.5em; align-items: flex-start; }
.row > section { flex: 1 1 420px; min-width: 0; } .row > section.table { flex: 0 1 auto; }
.plots { display: grid; grid-template-columns: repeat(auto-fit, minmax(520px, 1fr)); gap: 0 1.5em; }
"""


def _data_uri(path: Path, mime: str) -> str:
    return f"data:{mime};base64," + base64.b64encode(path.read_bytes()).decode("ascii")


def _format(key: str, value: Any, summary: dict[str, Any] | None = None) -> tuple[str, str]:
    """(label, text) of one summary entry (its label worded for ``summary``'s support kind)."""
    label, fmt = LABELS.get(key, (key, "{:.4g}"))
    label = support_label(key, label, summary or {})
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return label, "n/a"
    if isinstance(value, (list, tuple)):
        return label, ", ".join(map(str, value)) or "none"
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return label, str(value)
    try:
        return label, fmt.format(value)
    except (ValueError, TypeError):
        return label, str(value)


def _summary_rows(summary: dict[str, Any]) -> str:
    first = [k for k, _, _ in ROWS_BY_KIND[scenario_kind(summary)] if isinstance(k, str)]  # as the CLI prints
    keys = list(dict.fromkeys([*first, *LABELS]))
    keys = [k for k in keys if k in summary] + [k for k in summary if k not in LABELS
                                                and k not in ("scenario", "planner", "seed")]
    rows = []
    for key in keys:
        label, text = _format(key, summary[key], summary)
        css = ""
        if key == "success":
            css = " ok" if summary[key] else " bad"
        elif key in ("tipped", "stopped_early") and summary[key]:
            css = " bad"
        rows.append(f'<tr><th scope="row">{html.escape(label)}</th>'
                    f'<td class="value{css}">{html.escape(text)}</td></tr>')
    return "\n".join(rows)


def _figure(src: str, caption: str, alt: str) -> str:
    return (f'<figure><img src="{src}" alt="{html.escape(alt)}">'
            f"<figcaption>{html.escape(caption)}</figcaption></figure>")


def summary_missing(run_dir: str | Path) -> str | None:
    """Why ``run_dir`` has no usable ``summary.json`` (missing, unreadable, not a mapping), or None."""
    path = Path(run_dir) / SUMMARY_FILE
    if not path.is_file():
        return f"{SUMMARY_FILE} is missing"
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return f"{SUMMARY_FILE} cannot be read"
    return None if isinstance(data, dict) else f"{SUMMARY_FILE} is not a mapping"


def report_html(run_dir: str | Path, folder_name: str | None = None) -> str:
    """The text of ``report.html`` for the run folder ``run_dir``.

    ``folder_name`` is the name the page gives the folder (default: ``run_dir``'s own); a run
    built under a staging name passes the name it is renamed to.
    """
    run_dir = Path(run_dir)
    summary: dict[str, Any] = {}
    missing = summary_missing(run_dir)
    if missing is None:
        summary = json.loads((run_dir / SUMMARY_FILE).read_text(encoding="utf-8"))
    config_text = (run_dir / CONFIG_FILE).read_text(encoding="utf-8") if (run_dir / CONFIG_FILE).is_file() else ""
    description = ""
    if config_text:
        import yaml

        config = yaml.safe_load(config_text) or {}
        description = str(config.get("description", "") or "")
    shown = folder_name if folder_name is not None else run_dir.name
    name = str(summary.get("scenario", shown))
    planner = summary.get("planner")
    title = f"{name} with planner {planner}" if planner else name
    if "seed" in summary:
        title += f", seed {summary['seed']}"

    parts = [
        "<!DOCTYPE html>",
        '<html lang="en"><head><meta charset="utf-8">',
        '<meta name="viewport" content="width=device-width, initial-scale=1">',
        # nothing on this page may come from outside the file
        "<meta http-equiv=\"Content-Security-Policy\" content=\"default-src 'none'; img-src data:; "
        "media-src data:; style-src 'unsafe-inline'\">",
        f"<title>heavylift: {html.escape(title)}</title>",
        f"<style>{STYLE}</style></head><body>",
        f"<h1>{html.escape(title)}</h1>",
    ]
    if description:
        parts.append(f"<p>{html.escape(description)}</p>")
    parts.append(f'<p class="muted">run folder <code>{html.escape(shown)}</code></p>')
    if missing is not None:
        parts.append(f'<p class="warning"><strong>No summary:</strong> {html.escape(missing)}; '
                     "this page shows what the folder holds without it.</p>")
    snapshots = run_dir / SNAPSHOTS_FILE
    video = run_dir / VIDEO_FILE
    row = []
    if summary:
        row.append(f'<section class="table"><h2>Summary</h2><table>{_summary_rows(summary)}</table></section>')
    boundary = "the soles' hull" if summary.get("support") == "feet" else "the plate edge"
    if video.is_file():
        row.append(f'<section><h2>Replay</h2><figure><video controls muted loop playsinline preload="auto" '
                   f'src="{_data_uri(video, "video/mp4")}"></video>'
                   f"<figcaption>{VIDEO_FILE}: the run replayed from its log, in simulated time; measured ZMP "
                   f"red, robot CoM on the floor black, {html.escape(boundary)} yellow, in the scene and "
                   "seen from above in the corner (forward up).</figcaption></figure></section>")
    if row:
        parts.append(f'<div class="row">{"".join(row)}</div>')
    if snapshots.is_file():
        parts += ["<h2>Snapshots</h2>",
                  _figure(_data_uri(snapshots, "image/png"),
                          "At the phase changes and at the least ZMP margin (cf. the paper's Fig. 6).", SNAPSHOTS_FILE)]

    plots = sorted(p for p in run_dir.glob("*.png") if p.name != SNAPSHOTS_FILE and not p.name.startswith("."))
    if plots:
        parts.append("<h2>Plots</h2>")
        parts.append('<div class="plots">' + "".join(_figure(_data_uri(p, "image/png"), p.name, p.name)
                                                      for p in plots) + "</div>")
    if config_text:
        parts += ["<h2>Scenario</h2>", f"<details><summary>{CONFIG_FILE} (resolved)</summary>"
                  f"<pre>{html.escape(config_text)}</pre></details>"]
    parts.append("</body></html>\n")
    return "\n".join(parts)


def write_report(run_dir: str | Path, folder_name: str | None = None) -> Path:
    """Write ``run_dir/report.html`` (under a temporary name first) and return its path;
    ``folder_name`` as in :func:`report_html`."""
    from heavylift.io.outputs import write_atomically

    run_dir = Path(run_dir)
    return write_atomically(run_dir / REPORT_FILE, report_html(run_dir, folder_name))
