"""The ``bravo7`` command.

``bravo7 info [--model NAME]`` prints a model's tables and its forward kinematics at the thesis's
configuration q_d = [0, pi/2, 0, 0, pi/2, 0].

``bravo7 scenarios --out DIR`` runs the nine scenarios of ``bravo7.scenarios`` (with a progress bar
on a terminal) and writes per scenario a CSV, PNG plots and a GIF, and one ``summary.md``; one
subcommand per scenario runs one. Options: ``--model``, ``--medium``, ``--integrator``, ``--dt``,
``--arms`` (the Monte Carlo's sampled arms) — each subcommand accepts only those it reads —,
``--quick`` (a shortened run), ``--force`` (write into an ``--out`` that holds files); each
scenario's wall and CPU time is printed at the end. ``bravo7 identify LOG.csv ...`` fits a model to a log;
``bravo7 convert LOG.csv LOG.mcap`` writes a CSV log as MCAP (docs/logs.md);
``bravo7 virtual-arm`` runs a virtual arm (any preset but ``thesis``: a Bravo 7, the Bravo 5, the
Alpha 5); ``bravo7 view [LOG] [--arm URL] [--save FILE.html]`` shows the arm in 3-D in the browser
(``bravo7.viewer``); ``bravo7 --version``; ``python -m bravo7`` is the same command. Bad input, an unusable ``--out`` or a closed pipe is one line on stderr and a
non-zero exit.
"""

from __future__ import annotations

import argparse
import math
import sys
from typing import Optional, Sequence

import numpy as np

from . import PRESETS, Robot
from ._scenario_models import SCENARIO_MODELS

Q_D = np.array([0.0, math.pi / 2, 0.0, 0.0, math.pi / 2, 0.0])
FRESH_WATER_DENSITY = 1000.0  # kg/m^3
# What the integration manual (V3.0, Jan 2021, §3.1) says the arm weighs, in air and in water, kg,
# for the presets it covers. It lists no parts: what the figure includes is not stated.
_MANUAL_MASSES = {name: (9.0, 4.5) for name in ("bravo7", "bravo7_mk2", "bravo7_mk2_ft")}
_MANUAL_MASSES["bravo5_mk2"] = (7.5, 4.0)
# The document each preset's bodies come from, with its date.
_MASS_SOURCES = {
    "thesis": "the thesis's Table 6.2",
    "bravo7": "the 2020 document's Table 2 (Aug 2020)",
    "bravo7_mk2": "V2.0's Table 2 (Nov 2022)",
    "bravo7_mk2_ft": "V2.0's Tables 2 and 3, with the force-torque assembly (Nov 2022)",
    "bravo5_mk2": "V2.0's Table 8 (Nov 2022)",
    "alpha5": "Alpha V7 (Aug 2022)",
}
#: The arm each preset models, as ``bravo7 virtual-arm`` names it.
ARM_NAMES = {
    "thesis": "Bravo 7 (thesis model)",
    "bravo7": "Bravo 7",
    "bravo7_mk2": "Bravo 7 MK2",
    "bravo7_mk2_ft": "Bravo 7 MK2 with force-torque sensor",
    "bravo5_mk2": "Bravo 5 MK2",
    "alpha5": "Alpha 5",
}
#: ``--model`` choices of ``bravo7 virtual-arm`` and ``bravo7 identify``: every preset of a physical
#: arm, with an encoder map (all but ``thesis``).
PHYSICAL_MODELS = [name for name in PRESETS if name != "thesis"]


def _fmt(x: float, width: int = 9, digits: int = 4) -> str:
    if math.isinf(x):
        return f"{'-inf' if x < 0 else 'inf':>{width}}"
    return f"{x:>{width}.{digits}f}"


def _mass_sources(robot: Robot, bodies: list) -> list:
    """What the total mass counts, and what the integration manual's figure is beside it."""
    source = _MASS_SOURCES.get(robot.name, "the model's bodies")
    fixed = [b for b in bodies if b["joint"] is None]
    parts = f"all {len(bodies)} bodies of {source}, as listed above"
    if fixed:
        fixed_mass = " + ".join(f"{b['mass']:.3f}" for b in fixed)
        parts += f": the fixed base housing ({fixed_mass} kg), which never moves, included"
    jaws = [b for b in bodies if "jaws" in b["name"]]
    if jaws:
        parts += f", and the closed jaws ({jaws[0]['mass']:.3f} kg)"
    lines = [f"the total counts {parts}; no mounting kit, cable or payload."]
    if robot.name in _MANUAL_MASSES:
        air, water = _MANUAL_MASSES[robot.name]
        difference = robot.total_mass - air
        lines.append(
            f"integration manual V3.0 (Jan 2021, §3.1): {air:g} kg in air, {water:g} kg in water, for the whole arm with no parts listed, "
            f"so what it counts (jaws, base housing, connector) is not stated; {abs(difference):.2f} kg {'less' if difference > 0 else 'more'} "
            "than the bodies, a difference neither document explains"
            + (" (the manual predates the table)." if "2022" in source else ".")
        )
    return lines


def info(robot: Robot, out=None) -> None:
    """Prints the model's joint, DH and body tables and its FK at q_d (to ``out``, default stdout)."""
    w = (out or sys.stdout).write
    w(f"{robot!r}\n\n")
    w("Joints (q in rad; limits rad, rad/s, N·m)\n")
    w(f"  {'#':>2} {'name':<12} {'lower':>9} {'upper':>9} {'velocity':>9} {'effort':>9}  continuous\n")
    for i, name in enumerate(robot.joint_names):
        w(
            f"  {i + 1:>2} {name:<12} {_fmt(robot.lower[i])} {_fmt(robot.upper[i])} "
            f"{_fmt(robot.velocity_limit[i])} {_fmt(robot.effort_limit[i])}  {robot.continuous[i]}\n"
        )
    table = robot.dh_table
    if table is not None:
        w(f"\nDH table ({table['convention']}; m, rad; theta is the joint offset of R rows)\n")
        w(f"  {'row':>3} {'type':>4} {'d':>9} {'theta':>9} {'a':>9} {'alpha':>9}\n")
        for k in range(len(table["d"])):
            w(
                f"  {k:>3} {table['joint_types'][k]:>4} {_fmt(table['d'][k])} {_fmt(table['theta'][k])} "
                f"{_fmt(table['a'][k])} {_fmt(table['alpha'][k])}\n"
            )
    bodies = robot.bodies
    if bodies:
        w("\nBodies (in their link frames: mass kg, COM m, volume L, centre of buoyancy m)\n")
        w(f"  {'name':<22} {'joint':>5} {'mass':>6} {'com':>26} {'volume':>7} {'cob':>26}\n")
        for b in bodies:
            joint = "base" if b["joint"] is None else str(b["joint"] + 1)
            com = " ".join(f"{v:8.4f}" for v in b["com"])
            cob = " ".join(f"{v:8.4f}" for v in b["center_of_buoyancy"])
            w(f"  {b['name']:<22} {joint:>5} {b['mass']:6.3f} {com:>26} {1000 * b['volume']:7.3f} {cob:>26}\n")
        volume = sum(b["volume"] for b in bodies)
        w(
            f"  total mass {robot.total_mass:.3f} kg; displaced volume {1000 * volume:.3f} L; "
            f"apparent mass in fresh water {robot.total_mass - FRESH_WATER_DENSITY * volume:.3f} kg\n"
        )
        for line in _mass_sources(robot, bodies):
            w(f"  {line}\n")
    # The thesis's q_d for the six-joint arms; the table's zero for the others.
    q, label = (Q_D, "q_d = [0, pi/2, 0, 0, pi/2, 0]") if robot.dof == 6 else (np.zeros(robot.dof), "q = 0")
    pose = robot.fk(q)
    w(f"\nTool pose at {label} (world <- tool, m)\n")
    for row in pose:
        w("  [" + " ".join(f"{v:9.5f}" for v in row) + "]\n")
    wet = robot.copy()
    wet.set_medium("fresh_water")
    w(f"\nHolding torque g({label.split(' ')[0]}), N·m (gravity and buoyancy)\n")
    w("  air          [" + " ".join(f"{v:8.3f}" for v in robot.gravity_torque(q)) + "]\n")
    w("  fresh water  [" + " ".join(f"{v:8.3f}" for v in wet.gravity_torque(q)) + "]\n")
    if robot.name == "thesis":
        w("  -1000 * g(q_d) in air (the thesis's eq. 7.14 convention, N·mm): ["
          + " ".join(f"{v:.1f}" for v in -1000 * robot.gravity_torque(Q_D)) + "]\n")


def virtual_arm(args: argparse.Namespace) -> int:
    """``bravo7 virtual-arm``: serves until Ctrl-C (or ``--duration``), printing the real-time factor,
    late periods and traffic every ``--report-every`` seconds."""
    import time

    from .reach import VirtualArm

    robot = Robot.preset(args.model)
    robot.set_medium(args.medium)
    udp = None if args.udp == "none" else args.udp
    try:
        arm = VirtualArm(robot, udp=udp, serial=args.serial, baud=args.baud, noise=not args.no_noise, seed=args.seed, state=args.state)
    except ValueError as e:  # bravo7's errors are ValueErrors: a busy port, a malformed --state file
        print(f"bravo7 virtual-arm: {e}", file=sys.stderr)
        return 2
    where = [f"udp {arm.udp_address[0]}:{arm.udp_address[1]}"] if arm.udp_address else []
    if arm.serial_path:
        where.append(f"serial {arm.serial_path}")
    print(f"virtual {ARM_NAMES[args.model]} ({args.model}, {args.medium}, {robot.dof} joints: devices 0x01..{robot.dof + 1:#04x}) on {' and '.join(where)}; Ctrl-C stops it", flush=True)
    if arm.udp_address:
        # The client assumes a Bravo 7 unless told: say how to tell it.
        model = "" if args.model == "bravo7" else f", robot=bravo7.Robot.preset({args.model!r})"
        print(f"connect: bravo7.reach.Arm('udp://{arm.udp_address[0]}:{arm.udp_address[1]}'{model})", flush=True)
    if args.state is not None:
        print(f"obstacles kept in {args.state} (stored, answered and enforced)", flush=True)

    def report(status: dict) -> None:
        c = status["counters"]
        print(
            f"t = {status['time']:.1f} s  real-time factor {status['real_time_factor']:.4f}  late periods {status['late_periods']}"
            f"  margin {status['margin']:.0f}x  clients {status['clients']}  packets {c['packets']}  sent {c['sent']}  dropped {c['dropped']}",
            flush=True,
        )

    started = time.monotonic()
    next_report = started + args.report_every
    try:
        while arm.running and (args.duration is None or time.monotonic() - started < args.duration):
            time.sleep(0.05)
            if time.monotonic() >= next_report:
                report(arm.status())
                next_report += args.report_every
    except KeyboardInterrupt:
        pass
    final = arm.stop()
    if final is not None:
        report(final)
    return 0


def identify_command(args: argparse.Namespace) -> int:
    """``bravo7 identify LOG.csv --model M --medium X --out DIR``."""
    from . import identify

    robot = Robot.preset(args.model)
    robot.set_medium(args.medium)
    try:
        def read(path: str) -> identify.Log:
            # A .mcap log (ArmLog.to_mcap, bravo7 convert, a ROS 2 recording) or the client's CSV.
            if path.lower().endswith(".mcap"):
                return identify.Log.from_mcap(path, robot=robot, drop_nonfinite=args.drop_nonfinite)
            return identify.Log.from_csv(path, robot=robot, drop_nonfinite=args.drop_nonfinite)

        log = read(args.log)
        held_out = read(args.held_out) if args.held_out else None
        result = identify.identify(robot, log, held_out=held_out, cutoff=args.cutoff)
    except ValueError as e:  # bravo7's errors are ValueErrors: a bad log, a log that does not excite
        print(f"bravo7 identify: {e}", file=sys.stderr)
        return 2
    failed = _check_out(args.out, args.force)
    if failed:
        print(f"bravo7 identify: {failed}", file=sys.stderr)
        return 2
    files = result.write(args.out)
    print(result.report())
    print("wrote " + ", ".join(str(f) for f in files))
    return 0


def convert_command(args: argparse.Namespace) -> int:
    """``bravo7 convert LOG.csv LOG.mcap [--model M] [--run K] [--start-time NS] [--force]``."""
    import pathlib

    from .mcap import convert_csv

    out = pathlib.Path(args.out)
    if out.exists() and not args.force:
        print(f"bravo7 convert: {out} exists (choose another name, or pass --force to replace it)", file=sys.stderr)
        return 2
    try:
        said = convert_csv(args.log, out, Robot.preset(args.model), run=args.run, start_time=args.start_time)
    except (ValueError, TypeError, ImportError) as e:  # bravo7's errors are ValueErrors (InputTypeError a TypeError too)
        print(f"bravo7 convert: {e}", file=sys.stderr)
        return 2
    except OSError as e:  # the folder is not writable, the disk full: nothing is left behind
        print(f"bravo7 convert: cannot write {out}: {e.strerror or e}", file=sys.stderr)
        return 2
    print(f"wrote {out}: {said}")
    return 0


def _main(argv: Optional[Sequence[str]] = None) -> int:
    from . import __version__

    parser = argparse.ArgumentParser(prog="bravo7", description="Kinematics and dynamics of the Reach Bravo 7.")
    parser.add_argument("--version", action="version", version=f"bravo7 {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)
    p_info = sub.add_parser("info", help="print a model's tables and its FK at the thesis's pose q_d")
    p_info.add_argument("--model", default="bravo7", choices=PRESETS, help="preset to show (default: bravo7)")
    from . import scenarios  # matplotlib is imported only when a scenario draws
    from .scenarios.monte_carlo import QUICK_SAMPLES, SAMPLES

    helps = {
        "scenarios": "run all nine scenarios and write summary.md",
        "thesis-open-loop": "1: the thesis's simulations 1-3 under constant torque, four model variants",
        "closed-loop": "2: the same initial states under PD + gravity compensation and computed torque",
        "energy": "3: energy drift of free motion per integrator and step; energy loss to drag",
        "smolt-tank": "4: a straight-line pick-up of a dead smolt from the tank floor, computed torque",
        "workspace": "5: a million configurations: reach and manipulability, FK throughput",
        "on-the-wire": "6: the smolt-tank pick-up through the Reach protocol, client against a virtual arm",
        "identification": "7: identification of a perturbed arm from its excitation; true vs identified, held-out torques",
        "monte-carlo": "8: the smolt-tank task over arms sampled within the documents' tolerances (--arms), all local cores",
    }
    # The options each scenario reads (a subcommand accepts no other: `smolt-tank --medium air` would
    # otherwise be accepted and ignored, the smolt tank being water).
    all_options = {"model", "medium", "integrator", "dt"}
    uses = {
        "scenarios": all_options | {"arms"},
        "thesis-open-loop": all_options,
        "closed-loop": all_options,
        "energy": {"model", "medium"},
        "smolt-tank": {"model", "integrator", "dt"},
        "workspace": {"model"},
        "on-the-wire": {"model"},
        "identification": {"model", "medium"},
        "monte-carlo": {"model", "integrator", "dt", "arms"},
    }
    for name, text in helps.items():
        p = sub.add_parser(name, help=text, description=text)
        p.add_argument("--out", required=True, help="output folder: new, or empty (or any, with --force)")
        p.add_argument("--force", action="store_true", help="write into --out even if it holds files")
        if "model" in uses[name]:
            p.add_argument("--model", default="bravo7", choices=SCENARIO_MODELS,
                           help="the physical model, a six-joint Bravo 7 (default: bravo7); scenario 1 runs the thesis's model too")
        if "medium" in uses[name]:
            p.add_argument("--medium", default="fresh_water", choices=["air", "fresh_water", "sea_water"],
                           help="medium of the closed-loop runs, the wet variant of scenario 1, the drag part of scenario 3 "
                                "and the identification (default: fresh_water)")
        if "integrator" in uses[name]:
            p.add_argument("--integrator", default="auto", choices=["auto", "rk4", "semi_implicit_euler", "implicit_euler", "dormand_prince"],
                           help="integrator of the simulations (default: auto — implicit_euler for a model with joint friction "
                                "such as bravo7_mk2, whose stiff friction diverges under rk4, else rk4; scenario 3 compares all)")
        if "dt" in uses[name]:
            p.add_argument("--dt", type=float, default=1e-3, help="control period and output step, s (default: 0.001)")
        if "arms" in uses[name]:
            p.add_argument("--arms", default=None, metavar="N",
                           help=f"sampled arms of the Monte Carlo, scenario 8 (default: {SAMPLES}, {QUICK_SAMPLES} with --quick; "
                                "1000 for the full study)")
        p.add_argument("--quick", action="store_true", help="a shortened run (for tests)")
    p_arm = sub.add_parser(
        "virtual-arm",
        help="run a virtual arm (Bravo 7, Bravo 5, Alpha 5) that speaks the Reach protocol (UDP and/or serial) until Ctrl-C",
        description="A virtual Reach arm: the model's dynamics at 1 kHz on the wall clock behind the Reach protocol.",
    )
    p_arm.add_argument("--model", default="bravo7", choices=PHYSICAL_MODELS, help="the arm's model (default: bravo7)")
    p_arm.add_argument("--medium", default="fresh_water", choices=["air", "fresh_water", "sea_water"], help="medium (default: fresh_water)")
    p_arm.add_argument("--udp", default="127.0.0.1:6789", help="address to listen on, host:port (default: 127.0.0.1:6789; 'none' for none)")
    p_arm.add_argument("--serial", default=None, help="a serial device path, or 'pty' for a new pseudo-terminal (its path is printed)")
    p_arm.add_argument("--baud", type=int, default=115200, help="serial baud rate (default: 115200)")
    p_arm.add_argument("--no-noise", action="store_true", help="exact readings (no noise or quantisation)")
    p_arm.add_argument("--seed", type=int, default=0, help="seed of the reading noise (default: 0)")
    p_arm.add_argument("--state", default=None, metavar="FILE",
                       help="keep the workspace restrictions (obstacles) in FILE across restarts: loaded at start, rewritten when one is set (JSON, m)")
    p_arm.add_argument("--duration", type=float, default=None, help="stop after this many seconds (default: run until Ctrl-C)")
    p_arm.add_argument("--report-every", type=float, default=5.0, help="seconds between status lines (default: 5)")
    p_id = sub.add_parser(
        "identify",
        help="fit a model to a log of the arm (t, q, torque or current) and report how good the fit is",
        description="Identification: base parameters by weighted least squares with standard deviations, then a physically "
        "consistent model; the report, the parameters and the measured-vs-predicted torques go into --out.",
    )
    p_id.add_argument("log", help="the log: the client's CSV (bravo7.reach.Arm.record(...).to_csv) or an MCAP file (.mcap, docs/logs.md)")
    p_id.add_argument("--model", default="bravo7", choices=PHYSICAL_MODELS, help="the nominal model (default: bravo7)")
    p_id.add_argument("--medium", default="fresh_water", choices=["air", "fresh_water", "sea_water"], help="medium of the log (default: fresh_water)")
    p_id.add_argument("--out", required=True, help="output folder: new, or empty (or any, with --force)")
    p_id.add_argument("--force", action="store_true", help="write into --out even if it holds files")
    p_id.add_argument("--held-out", default=None, help="a second log to measure the prediction on (default: the identification log)")
    p_id.add_argument("--cutoff", type=float, default=2.0, help="low-pass cut-off of the position filter, Hz (default: 2)")
    p_id.add_argument("--drop-nonfinite", action="store_true", help="leave out rows with NaN or inf instead of refusing the log")
    p_view = sub.add_parser(
        "view",
        help="a 3-D view of the arm in the browser: posed by sliders, a replay of a log, or the live arm (until Ctrl-C)",
        description="A 3-D view of the arm, served on 127.0.0.1 (open the printed address). With a LOG (a CSV bravo7 wrote: "
        "Arm.record(...).to_csv, a scenario's; or an MCAP file of sensor_msgs/JointState) it replays it with a time slider; with "
        "--arm it shows the arm as it moves; with --save it writes a self-contained HTML recording and exits.",
    )
    p_view.add_argument("log", nargs="?", default=None, help="a log to replay (CSV or MCAP)")
    p_view.add_argument("--run", type=int, default=None, help="the run to replay, from a scenario's CSV that holds several (default: the first)")
    p_view.add_argument("--model", default="bravo7", choices=PRESETS, help="the arm's model (default: bravo7)")
    p_view.add_argument("--medium", default=None, choices=["air", "fresh_water", "sea_water"], help="medium, for the water's drawing (default: the model's)")
    p_view.add_argument("--arm", default=None, metavar="URL", help="follow a (virtual or real) arm: udp://host:port or serial:///dev/...")
    p_view.add_argument("--host", default="127.0.0.1", help="address to serve the page on (default: 127.0.0.1, this machine only)")
    p_view.add_argument("--port", type=int, default=None, help="TCP port (default: a free one)")
    p_view.add_argument("--show", action="append", default=[], metavar="GROUP",
                        help="also draw GROUP: hydrodynamics, buoyancy, frames (repeatable)")
    p_view.add_argument("--frames", default=None, choices=["tool", "all"], help="draw the tool's frame or every frame's axes")
    p_view.add_argument("--water-surface", type=float, default=None, metavar="Z", help="draw the water's surface at world height Z, m")
    p_view.add_argument("--meshes", default=None, metavar="URDF", help="draw your own URDF's <visual> meshes (bravo7 ships none) instead of the collision shapes")
    p_view.add_argument("--package-dir", action="append", default=[], metavar="DIR", help="a folder holding the URDF's package:// packages (repeatable)")
    p_view.add_argument("--save", default=None, metavar="FILE.html", help="write a self-contained HTML recording (the replay, or the pose) and exit")
    p_view.add_argument("--duration", type=float, default=None, help="stop after this many seconds (default: until Ctrl-C)")
    p_conv = sub.add_parser(
        "convert",
        help="convert a CSV log (the client's or a scenario's) to MCAP for Foxglove, Lichtblick or ros2 bag",
        description="A CSV log to MCAP: sensor_msgs/JointState on /joint_states, the frames on /tf, the motor currents on "
        "/joint_currents and the jaws on /jaw_state when the log has them (docs/logs.md).",
    )
    p_conv.add_argument("log", help="the CSV: the client's (bravo7.reach.Arm.record(...).to_csv) or a scenario's (bravo7 scenarios)")
    p_conv.add_argument("out", help="the MCAP file to write")
    p_conv.add_argument("--model", default="bravo7", choices=PRESETS, help="the robot: its joint names and frames (default: bravo7)")
    p_conv.add_argument("--run", type=int, default=None, help="the run to convert, from a scenario's CSV that holds several (its 'run' column)")
    p_conv.add_argument("--start-time", type=int, default=0, metavar="NS", help="the stamp of t = 0, ns (default: 0)")
    p_conv.add_argument("--force", action="store_true", help="replace OUT if it exists")
    args = parser.parse_args(argv)
    if args.command == "view":
        return view_command(args)
    if args.command == "convert":
        return convert_command(args)
    if args.command == "identify":
        return identify_command(args)
    if args.command == "info":
        info(Robot.preset(args.model))
        return 0
    if args.command == "virtual-arm":
        return virtual_arm(args)
    defaults = scenarios.Settings()
    arms = None
    if getattr(args, "arms", None) is not None:
        # Parsed here, not by argparse's int: "--arms 2.5" or "--arms 0" is named with what it expects.
        try:
            arms = int(args.arms, 10)
        except ValueError:
            arms = None
        if arms is None or arms < 1:
            parser.error(f"--arms: expected a whole number >= 1 (the sampled arms of scenario 8), got {args.arms!r}")
        if arms > 2**63:
            parser.error(f"--arms: expected at most 2**63 arms (their seeds are stored as int64), got {args.arms!r}")
    settings = scenarios.Settings(
        model=getattr(args, "model", defaults.model),
        medium=getattr(args, "medium", defaults.medium),
        integrator=getattr(args, "integrator", defaults.integrator),
        dt=getattr(args, "dt", defaults.dt),
        quick=args.quick,
        arms=arms,
    )
    if not (settings.dt > 0 and math.isfinite(settings.dt)):
        parser.error(f"--dt: expected a finite step > 0 s, got {settings.dt}")
    failed = _check_out(args.out, args.force)
    if failed:
        print(f"bravo7 {args.command}: {failed}", file=sys.stderr)
        return 2
    only = None if args.command == "scenarios" else [args.command]
    # The progress bar redraws one line with "\r": only for a person at a terminal, not into a log.
    reports = scenarios.run_all(args.out, settings, only=only, progress=sys.stderr.isatty())
    for r in reports:
        if r.timing is not None:
            beside = " (two at a time)" if r.timing.beside else ""
            print(f"{r.title}: {r.timing.wall:.1f} s wall{beside}, CPU {r.timing.cpu:.1f} s + {r.timing.workers_cpu:.1f} s in worker processes")
    print(f"wrote {args.out}/summary.md")
    return 0


def view_command(args) -> int:
    """``bravo7 view``: serves the view until Ctrl-C or ``--duration``; ``--save`` writes and exits."""
    import time

    from .viewer import GROUPS, View

    robot = Robot.preset(args.model)
    if args.medium is not None:
        robot.set_medium(args.medium)
    unknown = [g for g in args.show if g not in GROUPS]
    if unknown:
        print(f"bravo7 view: --show: expected one of {', '.join(GROUPS)}, got {unknown[0]!r}", file=sys.stderr)
        return 2
    if args.arm is not None and (args.log is not None or args.save is not None):
        print("bravo7 view: --arm follows the live arm: give it without a LOG or --save", file=sys.stderr)
        return 2
    if args.duration is not None and not (math.isfinite(args.duration) and args.duration >= 0):
        print(f"bravo7 view: --duration: expected a finite time >= 0 s, got {args.duration}", file=sys.stderr)
        return 2
    arm = None
    try:
        view = View(robot, host=args.host, port=args.port, show=args.show, frames=args.frames, water_surface=args.water_surface, meshes=args.meshes, package_dirs=args.package_dir)
    except (ValueError, OSError, ImportError) as e:
        print(f"bravo7 view: {e}", file=sys.stderr)
        return 2
    try:
        if args.log is not None:
            view.replay(args.log, play=args.save is None, run=args.run)
        elif args.run is not None:
            print("bravo7 view: --run picks a run of a LOG: give the LOG", file=sys.stderr)
            return 2
        if args.save is not None:
            path = view.save_html(args.save)
            print(f"wrote {path}")
            return 0
        if args.arm is not None:
            from .reach import Arm

            arm = Arm(args.arm, robot)
            view.follow(arm)
            deadline_first = time.monotonic() + 2.0
            while view.live_frames == 0 and time.monotonic() < deadline_first:
                time.sleep(0.05)
            if view.live_frames == 0:
                print(f"bravo7 view: warning: the arm at {args.arm} has not answered in 2 s ({view.live_errors} failed reads); the view keeps trying", file=sys.stderr)
        for note in view.notes:
            print(f"bravo7 view: not drawn: {note}", file=sys.stderr)
        print(f"bravo7 view: {view.url} (Ctrl-C stops)", flush=True)
        deadline = None if args.duration is None else time.monotonic() + args.duration
        while deadline is None or time.monotonic() < deadline:
            time.sleep(0.05 if deadline is None else min(0.05, max(0.0, deadline - time.monotonic())))
        return 0
    except (ValueError, OSError, ImportError) as e:  # bravo7's errors (a log that cannot be read, an arm URL that is not
        # one), a file or serial port that cannot be opened, viser or pyserial missing: one line each
        print(f"bravo7 view: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        return 0
    finally:
        view.close()
        if arm is not None:
            arm.close()


def _check_out(out: str, force: bool) -> Optional[str]:
    """Why ``--out`` cannot be written (None when it can): it must be a new or empty folder (or any
    folder, with ``--force``) that this process may write into. The folder is created."""
    import os
    import pathlib

    path = pathlib.Path(out)
    if path.exists() and not path.is_dir():
        return f"--out {out}: exists and is not a folder"
    if path.is_dir() and any(path.iterdir()) and not force:
        return f"--out {out}: the folder holds files already (choose a new one, or pass --force to write into it)"
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        return f"--out {out}: cannot be created: {e.strerror or e}"
    if not os.access(path, os.W_OK | os.X_OK):
        return f"--out {out}: this user may not write into it"
    return None


def main(argv: Optional[Sequence[str]] = None) -> int:
    """The ``bravo7`` command (see the module docs); returns the exit code."""
    try:
        return _main(argv)
    except BrokenPipeError:
        # The reader went away (`bravo7 info | head`): one line, no traceback, and no second error
        # when Python flushes stdout at exit.
        import os

        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        print("bravo7: the output was closed before everything was written", file=sys.stderr)
        return 1


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
