"""Monte Carlo throughput, in one run: bravo7.montecarlo.run locally (1 process, all cores) and on a
2-worker Dask LocalCluster on loopback, for scenario 8's task and for a near-empty task.

    python bench/montecarlo_benchmark.py [--samples 100] [--null-samples 400] [--repeat 3]

- Work per sample ``w``: the sampler plus the task, from the run in this process (``workers=1``,
  after one warm-up sample, which computes the task's lines once).
- Per configuration: wall time, tasks/s, samples/s, and the overhead per task
  ``(slots × wall − n × w) / tasks`` — the worker time not spent on samples (process start-up,
  pickling, scheduling, stragglers at the end) spread over the tasks; ``slots`` is the number of
  worker processes.
- The near-empty task (one gravity-torque call) with one sample per task shows the per-task cost
  of each engine alone.
- CPU time of the run (this process and the local pool's worker processes, which are waited for at
  the end of each run; ``os.times``) and samples per CPU-second: other jobs on the cores lengthen the
  wall time most, the CPU time less, so on a shared machine this says how much a run was slowed
  (a Dask cluster's workers are not this process's children: no CPU time for those rows).
The cluster's start-up is timed apart; each configuration runs ``--repeat`` times after a warm-up
run and the best wall time counts (other jobs on a shared machine only ever add time), with that
run's CPU time; the load average is printed before and after.
"""

from __future__ import annotations

import argparse
import logging
import os
import time
import warnings

import bravo7
from bravo7 import montecarlo as mc

Q = [0.3, 1.2, 0.8, -0.4, 1.0, 0.2]


def near_empty(arm, nominal):
    """One gravity-torque call: the sample's work is the sampler's."""
    return {"g": arm.gravity_torque(Q)}


REPEAT = 3


def cpu_seconds() -> float:
    """CPU time of this process and of its waited-for children (the local pool's workers), s."""
    t = os.times()
    return t.user + t.system + t.children_user + t.children_system


CPU = {}
"""Wall time of a timed() run -> its CPU time (for the rows)."""


def timed(**kwargs):
    """The run's results and its best wall time of REPEAT runs (CPU[best] is that run's CPU time)."""
    best = float("inf")
    for _ in range(REPEAT):
        start, cpu = time.perf_counter(), cpu_seconds()
        out = mc.run(**kwargs)
        wall = time.perf_counter() - start
        if wall < best:
            best = wall
            CPU[best] = cpu_seconds() - cpu
    return out, best


def one_process(task, robot, n: int):
    """The run in this process and the work per sample it shows."""
    mc.run(task, 1, robot=robot, workers=1)  # warm-up: the task's lines, imports
    out, wall = timed(task=task, n=n, robot=robot, workers=1)
    return out, wall, wall / n


def row(label: str, n: int, tasks: int, slots: int, wall: float, w: float, cpu: bool = True) -> str:
    overhead = (slots * wall - n * w) / tasks
    used = CPU.get(wall) if cpu else None
    spent = f"{used:.2f} | {n / used:.1f}" if used else "— | —"
    return f"| {label} | {n} | {tasks} | {slots} | {wall:.2f} | {tasks / wall:.1f} | {n / wall:.1f} | {1000 * overhead:.1f} | {spent} |"


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--samples", type=int, default=100)
    parser.add_argument("--null-samples", type=int, default=400)
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    global REPEAT
    REPEAT = args.repeat
    from distributed import Client, LocalCluster

    robot = bravo7.Robot.bravo7()
    robot.set_medium("fresh_water")
    task = mc.SmoltTank()
    n, m = args.samples, args.null_samples
    cores = mc.default_workers()
    print(f"load average before: {os.getloadavg()[0]:.2f}; {cores} cores")
    lines = [
        "| engine, task (chunk) | samples | tasks | worker processes | wall [s] | tasks/s | samples/s | overhead per task [ms] | CPU [s] | samples per CPU-s |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    reference, wall, w = one_process(task, robot, n)
    lines.append(row("this process, smolt tank (all)", n, 1, 1, wall, w))
    _, wall0, w0 = one_process(near_empty, robot, m)
    lines.append(row("this process, near-empty (all)", m, 1, 1, wall0, w0))
    print(f"work per sample: smolt tank {1000 * w:.1f} ms, near-empty task {1000 * w0:.2f} ms")

    tasks = min(n, 4 * cores)  # run()'s default: about four balanced tasks per worker
    out, wall = timed(task=task, n=n, robot=robot)
    assert out.tobytes() == reference.tobytes()
    lines.append(row(f"local pool, smolt tank ({n // tasks}–{-(-n // tasks)}, default)", n, tasks, cores, wall, w))
    out, wall = timed(task=task, n=n, robot=robot, chunk_size=1)
    assert out.tobytes() == reference.tobytes()
    lines.append(row("local pool, smolt tank (1)", n, n, cores, wall, w))
    _, wall = timed(task=near_empty, n=m, robot=robot, chunk_size=1)
    lines.append(row("local pool, near-empty (1)", m, m, cores, wall, w0))
    start = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # shutdown chatter of the cluster, not measured
        # silence_logs: a worker's heartbeat racing the scheduler's shutdown logs an error at exit.
        with LocalCluster(
            n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None, host="127.0.0.1", silence_logs=logging.CRITICAL
        ) as cluster, Client(cluster) as client:
            started = time.perf_counter() - start
            mc.run(task, 4, robot=robot, client=client, chunk_size=1)  # warm-up: imports, the task's lines
            mc.run(near_empty, 4, robot=robot, client=client, chunk_size=1)
            tasks = min(n, 8)
            out, wall = timed(task=task, n=n, robot=robot, client=client)
            assert out.tobytes() == reference.tobytes()
            lines.append(row(f"LocalCluster 2 workers, smolt tank ({n // tasks}–{-(-n // tasks)}, default)", n, tasks, 2, wall, w, cpu=False))
            out, wall = timed(task=task, n=n, robot=robot, client=client, chunk_size=1)
            assert out.tobytes() == reference.tobytes()
            lines.append(row("LocalCluster 2 workers, smolt tank (1)", n, n, 2, wall, w, cpu=False))
            _, wall = timed(task=near_empty, n=m, robot=robot, client=client, chunk_size=1)
            lines.append(row("LocalCluster 2 workers, near-empty (1)", m, m, 2, wall, w0, cpu=False))
    print(f"LocalCluster start-up {started:.2f} s (not in the table); every run bit-identical to the one-process run")
    print(f"load average after: {os.getloadavg()[0]:.2f}")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
