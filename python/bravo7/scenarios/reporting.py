"""The scenarios' written output: the CSV time series, summary.md, index.html, and the progress bar."""

from __future__ import annotations

import html
import os
import pathlib
import re
import sys
from typing import Optional, Sequence

import numpy as np

from .. import Robot, Simulation
from .common import Report, Settings, Timing


def write_csv(path: pathlib.Path, runs: Sequence[tuple[str, Simulation]], dof: int = 6, every: float = 0.01) -> None:
    """One CSV for a scenario: a ``run`` column (labels in the header), t, q, qd, tau and — when any
    run recorded it — energy, units in the column names; about one row per ``every`` seconds (every
    k-th sample, k stated per run in the header)."""
    header = []
    columns = ["run", "t [s]"] + [f"q{i + 1} [rad]" for i in range(dof)] + [f"qd{i + 1} [rad/s]" for i in range(dof)]
    columns += [f"tau{i + 1} [N*m]" for i in range(dof)]
    with_energy = any(len(sim.energy) == len(sim.t) for _, sim in runs)
    if with_energy:
        columns.append("energy [J]")
    blocks = []
    for k, (_, sim) in enumerate(runs):
        step = sim.t[1] - sim.t[0] if len(sim.t) > 1 else every
        stride = max(1, int(np.floor(every / step + 1e-9)))
        header.append(f"run {k}: {runs[k][0]} (every {stride}th sample: one row per {stride * step:g} s)")
        parts = [np.full(len(sim.t), k), sim.t, sim.q, sim.qd, sim.tau]
        if with_energy:
            # A run that did not record energy among runs that did: NaN, said in the header.
            energy = sim.energy if len(sim.energy) == len(sim.t) else np.full(len(sim.t), np.nan)
            if len(sim.energy) != len(sim.t):
                header[-1] += "; no energy recorded (NaN)"
            parts.append(energy)
        blocks.append(np.column_stack(parts)[::stride])
    data = np.vstack(blocks) if blocks else np.zeros((0, len(columns)))
    with open(path, "w") as f:
        for line in header:
            f.write(f"# {line}\n")
        f.write(",".join(columns) + "\n")
        np.savetxt(f, data, delimiter=",", fmt="%.9g")


def _list(values) -> str:
    return "[" + ", ".join(f"{float(v):g}" for v in values) + "]"


def _progress(done: int, total: int, label: str, elapsed: float, stream=sys.stderr) -> None:
    width = 30
    filled = int(width * done / total)
    stream.write(f"\r[{'#' * filled}{'-' * (width - filled)}] {done}/{total} {label:<24} {elapsed:6.1f} s")
    if done == total:
        stream.write("\n")
    stream.flush()


def run_times(reports: Sequence[Report], total: Optional[Timing] = None) -> list[str]:
    """summary.md's last section: each scenario's wall and CPU time (those ``run_all`` measured), the
    whole run's (``total``), and the load the machine was under (none when no report is timed)."""
    timed = [r for r in reports if r.timing is not None]
    if not timed:
        return []
    lines = [
        "## Run times",
        "",
        "| scenario | ran | wall [s] | CPU, its process [s] | CPU, worker processes [s] |",
        "|---|---|---|---|---|",
    ]
    for r in timed:
        assert r.timing is not None
        ran = "two at a time" if r.timing.beside else "alone"
        lines.append(f"| {r.title} | {ran} | {r.timing.wall:.1f} | {r.timing.cpu:.1f} | {r.timing.workers_cpu:.1f} |")
    if total is not None:
        lines.append(f"| all (the run itself) | | {total.wall:.1f} | {total.cpu:.1f} | {total.workers_cpu:.1f} |")
    try:
        load = f"the load average was {os.getloadavg()[0]:.1f} at the end, on {os.cpu_count()} cores"
    except (AttributeError, OSError):  # not on Unix
        load = "the load average is unknown here"
    lines += [
        "",
        "Scenarios that ran two at a time overlap: their wall times add up to more than the run's. A scenario "
        "run in a worker process has its CPU time in the 'its process' column; the run's own worker column "
        "holds all its worker processes' CPU time (those scenarios' with the processes' start-up, and the "
        f"Monte Carlo's arms). Other jobs on the cores lengthen wall time most, CPU time less ({load}).",
        "",
    ]
    return lines


def write_summary(out_dir: pathlib.Path, settings: Settings, reports: Sequence[Report], seconds: float, total: Optional[Timing] = None) -> pathlib.Path:
    """``summary.md``: the settings, each scenario's numbers, and its figures linked; then the run
    times (:func:`run_times`; ``total``: the whole run's)."""
    out = pathlib.Path(out_dir)
    text = [
        "# bravo7 scenarios",
        "",
        f"Model `{settings.model}`, medium `{settings.medium}`, integrator `{settings.integrator_for(Robot.preset(settings.model))}`, "
        f"dt = {settings.dt:g} s{' (quick run)' if settings.quick else ''}; {seconds:.1f} s in all.",
        "",
    ]
    if any("diverged" in line for r in reports for line in r.lines) and settings.integrator != "implicit_euler":
        friction = Robot.preset(settings.model).friction
        if friction["enabled"] and (np.any(friction["coulomb"] > 0) or np.any(friction["viscous"] > 0)):
            text += [
                f"Note: `{settings.model}` has actuator friction (smooth Coulomb and viscous) that is stiff for "
                f"explicit integrators at this step; runs that diverge below are that. Rerun with "
                f"`--integrator implicit_euler` (implicit in the friction).",
                "",
            ]
    for r in reports:
        text += [f"## {r.title}", "", *r.lines, ""]
        for f in r.files:
            rel = f.relative_to(out).as_posix()
            if f.suffix in (".png", ".gif"):
                text.append(f"![{f.stem}]({rel})")
            elif f.suffix == ".html":
                text.append(f"- 3-D replay (opens in a browser, no server): [{rel}]({rel})")
            else:
                text.append(f"- data: [{rel}]({rel})")
        text.append("")
    text += run_times(reports, total)
    path = out / "summary.md"
    path.write_text("\n".join(text))
    return path


def _inline(text: str) -> str:
    """Markdown's ``code``, **bold** and [links](x) of the summary's lines, as HTML (escaped first)."""
    out = html.escape(text, quote=False)
    out = re.sub(r"`([^`]*)`", r"<code>\1</code>", out)
    out = re.sub(r"\*\*([^*]+)\*\*", r"<b>\1</b>", out)
    return re.sub(r"\[([^\]]+)\]\(([^)]+)\)", r'<a href="\2">\1</a>', out)


def _lines_html(lines: Sequence[str]) -> list[str]:
    """A scenario's summary lines: markdown tables as tables, the rest as paragraphs."""
    out: list[str] = []
    table: list[str] = []

    def flush() -> None:
        rows = [[c.strip() for c in row.strip().strip("|").split("|")] for row in table if not set(row.replace("|", "").strip()) <= set("-: ")]
        if rows:
            out.append("<table>")
            out.append("<tr>" + "".join(f"<th>{_inline(c)}</th>" for c in rows[0]) + "</tr>")
            out.extend("<tr>" + "".join(f"<td>{_inline(c)}</td>" for c in row) + "</tr>" for row in rows[1:])
            out.append("</table>")
        table.clear()

    for line in lines:
        if line.lstrip().startswith("|"):
            table.append(line)
            continue
        flush()
        if line.strip():
            out.append(f"<p>{_inline(line)}</p>")
    flush()
    return out


def write_index(out_dir: pathlib.Path, reports: Sequence[Report]) -> pathlib.Path:
    """``index.html``: every scenario on one page — its numbers, its plots and GIF, and its 3-D
    replay (``*_3d.html``) in a frame with a link to open it alone. Paths are relative: the folder
    can be moved or sent as it is."""
    out = pathlib.Path(out_dir)
    body = ["<h1>bravo7 scenarios</h1>", '<p>The numbers are those of <a href="summary.md">summary.md</a>; each 3-D replay plays by itself (drag to turn the view, scroll to zoom; the timeline is at the bottom of its frame).</p>']
    body.append("<ul>" + "".join(f'<li><a href="#{html.escape(r.name)}">{html.escape(r.title)}</a></li>' for r in reports) + "</ul>")
    for r in reports:
        body.append(f'<h2 id="{html.escape(r.name)}">{html.escape(r.title)}</h2>')
        body += _lines_html(r.lines)
        for f in r.files:
            rel = html.escape(f.relative_to(out).as_posix())
            if f.suffix in (".png", ".gif"):
                body.append(f'<p><img src="{rel}" alt="{html.escape(f.stem)}"></p>')
            elif f.suffix == ".html":
                body.append(f'<p><a href="{rel}">open the 3-D replay alone</a></p><iframe src="{rel}" loading="lazy" title="3-D replay: {html.escape(r.title)}"></iframe>')
            else:
                body.append(f'<p>data: <a href="{rel}">{rel}</a></p>')
    page = [
        "<!doctype html>",
        '<html lang="en"><head><meta charset="utf-8"><title>bravo7 scenarios</title>',
        "<style>body{font-family:sans-serif;max-width:1100px;margin:2em auto;padding:0 1em;line-height:1.4}"
        "table{border-collapse:collapse;margin:0.5em 0}td,th{border:1px solid #ccc;padding:2px 6px;font-size:90%}"
        "img{max-width:100%}iframe{width:100%;height:520px;border:1px solid #ccc}code{background:#f3f3f3}</style>",
        "</head><body>",
        *body,
        "</body></html>",
    ]
    path = out / "index.html"
    path.write_text("\n".join(page), encoding="utf-8")
    return path
