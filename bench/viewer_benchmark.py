"""The 3-D view's update path: what drawing one frame costs the Python process (FK of every frame,
the transforms to viser, the closest collision pair and the page's text), as a share of one core at
30 frames/s, for the Bravo 7 MK2 (its 27 collision shapes + skeleton, drums and tool marker: 41
primitives on 8 frames). Measured twice: the draw call alone (process CPU time per frame), and a
10 s replay played at 30 frames/s to a connected headless Chromium (the whole process's CPU over
the run, the server's websocket thread included). Prints the CPU.

    PYTHONPATH=python python bench/viewer_benchmark.py [--chromium /usr/bin/chromium]
"""

from __future__ import annotations

import argparse
import shutil
import subprocess
import time

import numpy as np

import bravo7
from bravo7.viewer import FPS, View


def cpu_name() -> str:
    try:
        out = subprocess.run(["lscpu"], capture_output=True, text=True).stdout
        return next(line.split(":", 1)[1].strip() for line in out.splitlines() if line.startswith("Model name"))
    except (OSError, StopIteration):
        return "unknown CPU"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--chromium", default=shutil.which("chromium"), help="Chromium for the connected-page run (default: from PATH)")
    parser.add_argument("--frames", type=int, default=600, help="draw calls timed alone (default 600)")
    args = parser.parse_args()
    robot = bravo7.Robot.bravo7_mk2()
    print(f"CPU: {cpu_name()}")
    t = np.arange(0.0, 10.0, 1.0 / 1000)
    q = robot.home + 0.4 * np.sin(np.outer(t, np.linspace(0.5, 1.5, robot.dof)))
    with View(robot) as view:
        print(f"primitives: {sum(len(v) for v in view._nodes.values())} scene nodes on {view._frame_count} frames")
        view.replay((t, q), play=False)
        picks = np.linspace(0, len(t) - 1, args.frames).round().astype(int)
        began = time.process_time()
        for k in picks:
            view.set_q(q[k])
        per_frame = (time.process_time() - began) / args.frames
        print(f"draw alone: {1e3 * per_frame:.3f} ms CPU per frame = {100 * per_frame * FPS:.1f} % of one core at {FPS:g} frames/s")
        if args.chromium is None:
            print("no Chromium: the connected-page run is skipped")
            return
        from playwright.sync_api import sync_playwright

        with sync_playwright() as p:
            browser = p.chromium.launch(executable_path=args.chromium, args=["--enable-unsafe-swiftshader", "--use-angle=swiftshader", "--no-sandbox"])
            page = browser.new_page(viewport={"width": 800, "height": 600})
            page.goto(view.url)
            page.wait_for_timeout(3000)
            wall, cpu = time.monotonic(), time.process_time()
            view.play(True)
            time.sleep(10.0)
            view.play(False)
            wall, cpu = time.monotonic() - wall, time.process_time() - cpu
            browser.close()
        print(f"replay to a connected page: {100 * cpu / wall:.1f} % of one core over {wall:.1f} s at {FPS:g} frames/s (the whole Python process)")
    live(robot=bravo7.Robot.bravo7())


def live(robot: bravo7.Robot, seconds: float = 5.0) -> None:
    """A client's own loop (``arm.read()`` back to back, as a controller polls) against a virtual
    arm on loopback, for ``seconds`` alone and then with a view following the arm through a second
    client: the loop's rate both ways, and the frames the view drew per second."""
    from bravo7.reach import Arm, VirtualArm

    def loop(arm: Arm) -> float:
        count, end = 0, time.monotonic() + seconds
        while time.monotonic() < end:
            arm.read()
            count += 1
        return count / seconds

    with VirtualArm(robot, noise=False) as sim, Arm(sim.url, robot) as client, Arm(sim.url, robot) as link:
        loop(client)  # warm-up: the first second of a virtual arm and a client is slower
        before = loop(client)
        with View(robot) as view:
            view.follow(link)
            together = loop(client)
            frames = view.live_frames
        after = loop(client)
        alone = (before + after) / 2
        print(
            f"live: the client's read loop {before:.0f} and {after:.0f} reads/s alone (before and after), {together:.0f} reads/s "
            f"with a view following ({100 * (together / alone - 1):+.0f} % on their mean); the view drew {frames / seconds:.1f} frames/s"
        )


if __name__ == "__main__":
    main()
