"""The scenarios: the thesis's open-loop simulations and the studies its future work asked for.

Each scenario is a function ``name(out_dir, settings) -> Report`` that writes, into its own folder,
a CSV time series, PNG plots, a GIF of the arm (drawn from the FK of every frame) with its 3-D replay
beside it (``*_3d.html``, self-contained: ``bravo7.viewer``), and returns the key numbers for
``summary.md``. ``run_all`` runs the ten and writes the summary and ``index.html`` (every scenario's
numbers, plots and replays on one page); the ``bravo7``
command exposes each as a subcommand and all of them as ``bravo7 scenarios --out DIR``.

One module per scenario (each says what it runs): 1. ``thesis_open_loop``, 2. ``closed_loop``,
3. ``energy``, 4. ``smolt_tank``, 5. ``workspace``, 6. ``on_the_wire``, 7. ``identification``,
8. ``monte_carlo`` (the smolt-tank task over 100 arms, ``--arms N`` for more, sampled within the
documents' tolerances, by ``bravo7.montecarlo``), 9. ``keep_out`` (the tank's wall, floor and the
base's frame as obstacles), 10. ``optimal_pick_up`` (scenario 4's way down planned for the least
actuator effort by trajectory optimisation); shared pieces in ``common`` (settings, reports,
the re-mapping between models' variables, runs, metrics), ``plotting`` (matplotlib, figures, GIFs)
and ``reporting`` (CSV, summary.md, progress bar). This package re-exports their public names.

Needs matplotlib, and scipy for scenario 7 (``pip install "bravo7[plots]"`` installs both). All units SI; joint angles in the plots of
scenario 1 are in the thesis's variables so that the four variants share axes.
"""

from __future__ import annotations

import concurrent.futures
import multiprocessing
import pathlib
import time
import warnings
from typing import Callable, Optional, Sequence

from .._scenario_models import SCENARIO_MODELS
from .. import montecarlo as mc
from .common import CT_KD, CT_KP, Q_D, THESIS_INITIAL_STATES, Report, Settings, Timing, _clock, _one_blas_thread, _since, model_to_thesis, thesis_to_model
from .plotting import animate, plot_joints
from .reporting import _progress, write_csv, write_index, write_summary

# Each scenario module is named after its function; importing the function here makes
# ``bravo7.scenarios.energy`` (etc.) the function, as it was before the split.
from .thesis_open_loop import THESIS_HORIZON, thesis_open_loop
from .closed_loop import PD_KD, PD_KP, closed_loop
from .energy import energy, semi_implicit_outcome
from .smolt_tank import SMOLT_DENSITY, SMOLT_MASS, STOWED_Q, TANK_DEPTH, smolt_tank
from .workspace import workspace
from .on_the_wire import on_the_wire
from .identification import identification
from .monte_carlo import monte_carlo
from .keep_out import keep_out
from .optimal_pick_up import optimal_pick_up

__all__ = [
    "CT_KD",
    "CT_KP",
    "PD_KD",
    "PD_KP",
    "Q_D",
    "SCENARIOS",
    "SIDE_BY_SIDE",
    "SCENARIO_MODELS",
    "SMOLT_DENSITY",
    "SMOLT_MASS",
    "STOWED_Q",
    "TANK_DEPTH",
    "THESIS_HORIZON",
    "THESIS_INITIAL_STATES",
    "Report",
    "Settings",
    "Timing",
    "animate",
    "closed_loop",
    "energy",
    "model_to_thesis",
    "plot_joints",
    "run_all",
    "semi_implicit_outcome",
    "smolt_tank",
    "thesis_open_loop",
    "thesis_to_model",
    "workspace",
    "on_the_wire",
    "identification",
    "monte_carlo",
    "keep_out",
    "optimal_pick_up",
    "write_csv",
    "write_index",
    "write_summary",
]

SCENARIOS: dict[str, Callable[[pathlib.Path, Settings], Report]] = {
    "thesis-open-loop": thesis_open_loop,
    "closed-loop": closed_loop,
    "energy": energy,
    "smolt-tank": smolt_tank,
    "workspace": workspace,
    "on-the-wire": on_the_wire,
    "identification": identification,
    "monte-carlo": monte_carlo,
    "keep-out": keep_out,
    "optimal-pick-up": optimal_pick_up,
}
"""Subcommand name → scenario function."""


SIDE_BY_SIDE = ("identification", "thesis-open-loop", "smolt-tank", "closed-loop", "energy")
"""The scenarios that run two at a time on two or more cores (in worker processes, longest first):
each computes on one core and times nothing of its own. The workspace (which times FK on all
cores), the wire (a real-time loop's jitter and latency) and the Monte Carlo (all cores) run alone."""


def _folder(out: pathlib.Path, name: str) -> pathlib.Path:
    return out / f"{list(SCENARIOS).index(name) + 1}_{name.replace('-', '_')}"


def _run_one(name: str, out: pathlib.Path, settings: Settings, beside: bool = False) -> tuple[Report, list[tuple]]:
    """One scenario with its timing, and the warnings it raised (a worker process hands them back
    for the caller's filters to judge: the tests turn them into errors)."""
    with warnings.catch_warnings(record=True) as caught, _one_blas_thread():
        warnings.simplefilter("always")
        began = _clock()
        folder = _folder(out, name)
        report = SCENARIOS[name](folder, settings)
        report.timing = _since(began)
    # The 3-D replays the GIFs' `animate` wrote beside them (a scenario that writes one itself lists it).
    report.files += [f for f in sorted(folder.glob("*_3d.html")) if f not in report.files]
    report.timing.beside = beside
    return report, [(str(w.message), w.category, w.filename, w.lineno) for w in caught]


def run_all(out_dir, settings: Optional[Settings] = None, only: Optional[Sequence[str]] = None, progress: bool = True) -> list[Report]:
    """Runs the scenarios (all, or those named in ``only``) into ``out_dir`` and writes summary.md;
    each report carries its wall and CPU time (``Report.timing``). On two or more cores the
    ``SIDE_BY_SIDE`` ones run two at a time in worker processes (started by ``spawn``: a script that
    calls this needs the ``if __name__ == "__main__":`` guard), the others alone, after them."""
    settings = settings or Settings()
    out = pathlib.Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    names = list(only) if only else list(SCENARIOS)
    start = time.perf_counter()
    began = _clock()
    done: dict[str, Report] = {}

    def finished(name: str, report: Report, caught: list[tuple]) -> None:
        done[name] = report
        for message, category, filename, lineno in caught:
            warnings.warn_explicit(message, category, filename, lineno)
        if progress:
            _progress(len(done), len(names), name, time.perf_counter() - start)

    if progress:
        _progress(0, len(names), names[0], 0.0)
    together = [name for name in SIDE_BY_SIDE if name in names] if mc.default_workers() >= 2 else []
    if len(together) >= 2:
        # spawn, not fork, as the Monte Carlo's pool: a forked child can inherit a held lock.
        context = multiprocessing.get_context("spawn")
        with concurrent.futures.ProcessPoolExecutor(max_workers=2, mp_context=context) as pool:
            futures = {pool.submit(_run_one, name, out, settings, True): name for name in together}
            for future in concurrent.futures.as_completed(futures):
                finished(futures[future], *future.result())
    for name in names:
        if name not in done:
            finished(name, *_run_one(name, out, settings))
    if progress:
        _progress(len(names), len(names), "done", time.perf_counter() - start)
    reports = [done[name] for name in names]
    total = _since(began)
    write_summary(out, settings, reports, total.wall, total)
    write_index(out, reports)
    return reports
