"""`bravo7 scenarios --out DIR`: every promised file, on a shortened run; the scenario numbers that
can be checked independently."""

import contextlib
import io
import pathlib
import re
import subprocess
import sys
import time

import numpy as np
import pytest

pytest.importorskip("matplotlib")
from PIL import Image  # noqa: E402  (matplotlib depends on Pillow)

import bravo7  # noqa: E402
from bravo7 import montecarlo, scenarios  # noqa: E402
from bravo7.cli import main  # noqa: E402

FOLDERS = ["1_thesis_open_loop", "2_closed_loop", "3_energy", "4_smolt_tank", "5_workspace", "10_optimal_pick_up"]


@pytest.fixture(scope="module")
def quick_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("scenarios")
    printed = io.StringIO()
    start = time.perf_counter()
    with contextlib.redirect_stdout(printed):
        assert main(["scenarios", "--out", str(out), "--quick"]) == 0
    # What the command printed, and how long it took as the test saw it (kept beside its output).
    (out / "stdout.txt").write_text(printed.getvalue())
    (out / "seconds.txt").write_text(str(time.perf_counter() - start))
    return out


def test_every_promised_file_is_written(quick_run):
    summary = (quick_run / "summary.md").read_text()
    for folder in FOLDERS:
        d = quick_run / folder
        csvs, pngs, gifs = list(d.glob("*.csv")), list(d.glob("*.png")), list(d.glob("*.gif"))
        assert csvs and pngs and gifs, folder
        for png in pngs:
            with Image.open(png) as img:
                assert img.format == "PNG" and png.stat().st_size > 10_000
        for gif in gifs:
            with Image.open(gif) as img:
                assert img.format == "GIF" and img.n_frames > 5
        for csv in csvs:
            data = np.loadtxt(csv, delimiter=",", ndmin=2, **_skip_header(csv))
            names = _column_names(csv)
            assert data.shape[0] > 10 and len(names) == data.shape[1]
            # Units in every column name but the run's index; no column that is NaN throughout.
            assert all(re.search(r"\[[^]]+\]$", n) for n in names if n != "run"), names
            assert not np.isnan(data).all(axis=0).any(), names
            finite = [k for k, n in enumerate(names) if not n.startswith("energy")]
            assert np.isfinite(data[:, finite]).all()
        for f in csvs + pngs + gifs:
            assert f"{folder}/{f.name}" in summary, f"{f} not linked in summary.md"
    # Every link in the summary resolves.
    for link in re.findall(r"\]\(([^)]+)\)", summary):
        assert (quick_run / link).is_file(), link


def test_every_motion_has_its_3d_replay_and_index_html_gathers_them(quick_run):
    """Each scenario's folder but the Monte Carlo's (a hundred arms, no one motion) holds a
    self-contained 3-D replay (viser's client and the scene inlined), linked from summary.md and
    from index.html, whose every link and image resolves."""
    summary = (quick_run / "summary.md").read_text()
    index = (quick_run / "index.html").read_text()
    folders = sorted(d for d in quick_run.iterdir() if d.is_dir())
    assert len(folders) == 10
    for d in folders:
        replays = sorted(d.glob("*_3d.html"))
        if d.name == "8_monte_carlo":
            assert not replays
            continue
        assert len(replays) == 1, d.name
        text = replays[0].read_text()
        assert replays[0].stat().st_size > 100_000 and "__VISER_EMBED_DATA__" in text
        rel = f"{d.name}/{replays[0].name}"
        assert rel in summary and f'src="{rel}"' in index
    links = re.findall(r'(?:src|href)="([^"#:]+)"', index)
    assert len(links) > 30
    for link in links:
        assert (quick_run / link).is_file(), link


def _column_names(csv):
    with open(csv) as f:
        for line in f:
            if not line.startswith("#"):
                return line.strip().split(",")
    return []


def _skip_header(csv):
    """np.loadtxt arguments: skip the comment lines and the column-name line."""
    with open(csv) as f:
        lines = 0
        for line in f:
            lines += 1
            if not line.startswith("#"):
                break
    return {"skiprows": lines}


def test_summary_reports_the_thesis_torque_and_closed_loop_settling(quick_run):
    summary = (quick_run / "summary.md").read_text()
    assert "-6132.9, -6026.4, -45.8, 1271.9" in summary  # eq. 7.14 reproduced from the thesis's model
    assert "| sim1 | thesis model, thesis conventions | never" in summary
    rows = [line for line in summary.splitlines() if line.startswith("| computed torque | sim")]
    assert len(rows) == 3


def test_one_scenario_as_a_subcommand_and_the_console_script(tmp_path):
    out = tmp_path / "tank"
    done = subprocess.run([sys.executable, "-m", "bravo7.cli", "smolt-tank", "--out", str(out), "--quick"], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert (out / "4_smolt_tank" / "tracking.png").is_file() and (out / "summary.md").is_file()
    assert "\r" not in done.stderr  # no progress bar into a pipe (a log)
    bad = subprocess.run([sys.executable, "-m", "bravo7.cli", "smolt-tank", "--out", str(out), "--dt", "-1"], capture_output=True, text=True)
    assert bad.returncode == 2 and "--dt: expected a finite step > 0 s, got -1.0" in bad.stderr


def test_smolt_tank_tracks_its_line_and_respects_the_limits(tmp_path):
    report = scenarios.smolt_tank(tmp_path, scenarios.Settings(quick=True))
    text = "\n".join(report.lines)
    deviation = float(re.search(r"largest jaw-tip distance from the line \| ([\d.]+) mm", text).group(1))
    torque = float(re.search(r"peak torque / effort limit \(joint\) \| ([\d.]+)", text).group(1))
    speed = float(re.search(r"peak speed / velocity limit \(joint\) \| ([\d.]+)", text).group(1))
    assert deviation < 0.1 and torque < 1.0 and speed < 1.0


def test_thesis_variables_map_to_the_same_physical_pose():
    thesis, physical, mk2 = bravo7.Robot.thesis(), bravo7.Robot.bravo7(), bravo7.Robot.bravo7_mk2()
    for q in np.random.default_rng(3).uniform(-1, 1, (20, 6)) + scenarios.Q_D:
        qb = scenarios.thesis_to_model(physical, q)
        # Every DH frame of the 2020 table sits where the thesis's Table 6.2 puts it.
        assert np.abs(thesis.fk_all(q)[:7] - physical.fk_all(qb)[:7]).max() < 1e-12
        assert np.allclose(scenarios.model_to_thesis(physical, qb), q)
        assert np.allclose(scenarios.model_to_thesis(mk2, scenarios.thesis_to_model(mk2, q)), q)


def test_the_identification_scenario_writes_its_table_plots_and_model(quick_run):
    """Scenario 7 (quick: 20 s at 250 Hz): the true vs identified table, the held-out plot, the
    identified model; its numbers are those of bravo7.identify, checked in test_identify.py."""
    folder = quick_run / "7_identification"
    for name in ["report.md", "parameters.csv", "base_parameters.csv", "identified.urdf", "torques.png", "held_out_torques.png", "true_vs_identified.csv", "excitation.gif"]:
        assert (folder / name).is_file(), name
    summary = (quick_run / "summary.md").read_text()
    section = summary[summary.index("## 7. Identification") :]
    assert "| base parameter | unit | nominal | true | identified (WLS) | σ |" in section
    assert section.count("\n| ") > 80  # a row per base parameter
    assert "Every identified RMS error is within half the noise (0.05 N·m)" in section  # the scenario's conclusion
    bravo7.Robot.from_urdf((folder / "identified.urdf").read_text(), tip_link="tool")


def test_continuous_joints_are_drawn_wrapped_and_the_others_as_they_are():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from bravo7.scenarios import plot_joints

    robot = bravo7.Robot.bravo7()
    assert robot.continuous == [False] * 5 + [True]  # the wrist roll has no end stops
    t = np.linspace(0, 1, 200)
    q = np.outer(t, np.full(6, 20.0))  # every joint climbs to 20 rad
    fig, ax = plt.subplots()
    plot_joints(ax, t, q, "climb", robot.continuous)
    lines = ax.get_lines()
    wrist = lines[5].get_ydata()
    assert np.nanmax(wrist) < np.pi and np.nanmin(wrist) >= -np.pi and np.isnan(wrist).sum() == 3  # 20 rad: three wraps
    np.testing.assert_array_equal(lines[0].get_ydata(), q[:, 0])
    plt.close(fig)



def test_the_thesis_simulations_plot_every_panel_unwrapped_and_say_so(tmp_path, monkeypatch):
    """One rule in sim1..3_joint_angles.png: no panel wraps (a wrapped line jumps by ~2π or breaks
    at NaN), the title says so; the full 10 s, where the physical arm's wrist spins in air."""
    import importlib

    module = importlib.import_module("bravo7.scenarios.thesis_open_loop")
    seen = []

    def keep(fig, path):
        seen.append((fig.get_suptitle(), [line.get_ydata() for ax in fig.axes for line in ax.get_lines()]))
        return original(fig, path)

    original = module._save
    monkeypatch.setattr(module, "_save", keep)
    module.thesis_open_loop(tmp_path, scenarios.Settings())
    assert len(seen) == 3
    spun = 0.0
    for title, lines in seen:
        assert "unwrapped" in title
        for y in lines:
            y = np.asarray(y, float)
            if y.size < 2:
                continue  # a divergence marker
            assert np.isfinite(y).all() and np.abs(np.diff(y)).max() < np.pi
            spun = max(spun, np.abs(y).max())
    assert spun > 2 * np.pi  # some joint turned more than once, and is drawn so


def test_every_scenario_figure_has_a_title_and_every_panel_an_x_axis_label(tmp_path, monkeypatch):
    """What a newcomer reads first: each PNG says what it shows (a title) and each panel what its
    x axis is (its own label, or that of a panel it shares the axis with)."""
    import importlib

    figures = []
    for name in ("thesis_open_loop", "closed_loop", "energy", "smolt_tank", "workspace", "identification", "monte_carlo", "keep_out"):
        module = importlib.import_module(f"bravo7.scenarios.{name}")
        original = module._save

        def keep(fig, path, original=original):
            panels = [ax for ax in fig.axes if ax.get_lines() or ax.patches or ax.collections]
            unlabelled = [
                ax.get_title() for ax in panels
                if not any(other.get_xlabel() for other in ax.get_shared_x_axes().get_siblings(ax)) and ax.get_label() != "<colorbar>"
            ]
            figures.append((path.name, fig.get_suptitle(), unlabelled))
            return original(fig, path)

        monkeypatch.setattr(module, "_save", keep)
        getattr(scenarios, name)(tmp_path / name, scenarios.Settings(quick=True))
    assert len(figures) >= 9, figures
    for png, title, unlabelled in figures:
        assert title.strip(), f"{png} has no title"
        assert not unlabelled, f"{png}: panels without an x-axis label: {unlabelled}"

def test_the_gif_palette_keeps_few_colours_exactly_and_maps_the_rest_to_the_nearest(tmp_path):
    """The GIFs' shared palette (scenarios.plotting._shared_palette): frames of at most 256 colours
    come back pixel for pixel; with more, the 256 most common stay exact and every other pixel takes
    the nearest of them, checked against a brute-force search written here."""
    from bravo7.scenarios.plotting import _shared_palette

    rng = np.random.default_rng(4)

    def words(rgb):  # (h, w, 3) uint8 → r | g << 8 | b << 16, as the canvas's buffer reads
        rgb = rgb.astype(np.uint32)
        return rgb[..., 0] | rgb[..., 1] << 8 | rgb[..., 2] << 16

    def decoded(image):
        return np.asarray(image.convert("RGB"))

    colours = rng.integers(0, 256, (200, 3), dtype=np.uint8)
    frames = [colours[rng.integers(0, 200, (30, 40))] for _ in range(3)]
    images = _shared_palette([words(f) for f in frames])
    for frame, image in zip(frames, images):
        assert image.mode == "P"
        np.testing.assert_array_equal(decoded(image), frame)
    # 300 common colours (40 pixels each) and 40 rare ones (1 pixel each), in one row: the counted
    # pixels (every other column) hold ~20 of each common colour, so the palette is 256 of them.
    common = rng.integers(0, 256, (300, 3), dtype=np.uint8)
    rare = rng.integers(0, 256, (40, 3), dtype=np.uint8)
    frame = rng.permutation(np.concatenate([np.repeat(common, 40, axis=0), rare])).reshape(1, -1, 3)
    (image,) = _shared_palette([words(frame)])
    out = decoded(image)
    palette = np.unique(out.reshape(-1, 3), axis=0)
    assert len(palette) <= 256
    flat_in, flat_out = frame.reshape(-1, 3).astype(int), out.reshape(-1, 3).astype(int)
    best = ((flat_in[:, None, :] - palette[None, :, :].astype(int)) ** 2).sum(axis=-1).min(axis=1)
    np.testing.assert_array_equal(((flat_in - flat_out) ** 2).sum(axis=-1), best)  # no pixel has a nearer palette colour
    kept = {tuple(c) for c in palette}
    assert sum(tuple(c) in kept for c in common) == 256  # the common colours make the palette


def test_the_monte_carlo_scenario_writes_its_samples_and_histograms(quick_run):
    """Scenario 8 (quick: 8 arms): one CSV row per arm with units, the histograms, the quantile table;
    its nominal arm is scenario 4's run, and the sampled arms, tracked by the nominal model's
    controller, are worse than it."""
    folder = quick_run / "8_monte_carlo"
    csv, png = folder / "samples.csv", folder / "histograms.png"
    with Image.open(png) as img:
        assert img.format == "PNG" and png.stat().st_size > 10_000
    names = _column_names(csv)
    data = np.loadtxt(csv, delimiter=",", ndmin=2, **_skip_header(csv))
    assert data.shape == (8, len(names)) and names[:2] == ["sample", "seed"]
    assert all(re.search(r"\[[^]]+\]$", n) for n in names[2:]), names
    assert list(data[:, 1]) == list(range(8))  # seed 0 + i
    summary = (quick_run / "summary.md").read_text()
    section = summary[summary.index("## 8. Monte Carlo") :]
    assert "8_monte_carlo/samples.csv" in section and "8_monte_carlo/histograms.png" in section
    tip_max = data[:, names.index("tip_error_max [m]")]
    worst = re.search(r"The worst arm \(largest jaw-tip tracking error\) is sample (\d+), seed (\d+): ([\d.]+) mm", section)
    assert worst and int(worst.group(2)) == int(data[tip_max.argmax(), 1]) and abs(float(worst.group(3)) - 1000 * tip_max.max()) < 1e-3
    scenario_4 = float(re.search(r"largest jaw-tip tracking error \(to the reference point at the same instant\) \| ([\d.]+) mm", summary).group(1))
    nominal = float(re.search(r"\| largest jaw-tip tracking error \[mm\] \| ([\d.e-]+) \|", section).group(1))
    assert abs(nominal - scenario_4) < 1e-4 and (1000 * tip_max > 10 * nominal).all()


def _number(pattern: str, text: str) -> float:
    found = re.search(pattern, text)
    assert found, pattern
    return float(found.group(1))


def test_each_scenario_says_its_wall_and_cpu_time(quick_run):
    """The run's times, per scenario, in summary.md and on stdout: wall time and the CPU time of its
    process and of the worker processes it started (the Monte Carlo's pool: the arms' CPU time). On
    two cores the scenarios that time nothing ran two at a time, the others alone."""
    summary = (quick_run / "summary.md").read_text()
    section = summary[summary.index("## Run times") :]
    printed = (quick_run / "stdout.txt").read_text()
    titles = re.findall(r"^## (\d+\. .+)$", summary, flags=re.M)
    assert len(titles) == len(scenarios.SCENARIOS) == 10
    two_cores = montecarlo.default_workers() >= 2
    walls = []
    for title, name in zip(titles, scenarios.SCENARIOS):
        row = re.search(rf"^\| {re.escape(title)} \| (alone|two at a time) \| ([\d.]+) \| ([\d.]+) \| ([\d.]+) \|$", section, flags=re.M)
        assert row, title
        ran, (wall, cpu, workers) = row.group(1), map(float, row.groups()[1:])
        walls.append(wall)
        assert ran == ("two at a time" if two_cores and name in scenarios.SIDE_BY_SIDE else "alone"), title
        beside = " (two at a time)" if ran != "alone" else ""
        assert f"{title}: {wall:.1f} s wall{beside}, CPU {cpu:.1f} s + {workers:.1f} s in worker processes" in printed
        # The Monte Carlo's arms run in its pool (8 arms, one process per core); the others start
        # no workers (at most a helper program, such as matplotlib's font lookup).
        if name == "monte-carlo":
            assert workers > 0 or not two_cores, (title, workers)
        else:
            assert workers < 0.5, (title, workers)
    total = re.search(r"(?m)^\| all \(the run itself\) \| \| ([\d.]+) \| ([\d.]+) \| ([\d.]+) \|$", section)
    assert total, section
    # The run takes at least its longest scenario, and no more than the test waited for it.
    assert max(walls) <= float(total.group(1)) + 0.05 <= float((quick_run / "seconds.txt").read_text()) + 0.1
    assert f"{float(total.group(1)):.1f} s in all" in summary and "load average" in section


def test_the_monte_carlo_takes_its_arms_from_the_command_line(tmp_path, capsys):
    """--arms sets scenario 8's sample count (a run of 3 here, quick) and the summary's bounds follow
    it: no divergence in 3 arms bounds the divergent share only below 1 - 0.05^(1/3) = 63 %."""
    out = tmp_path / "mc"
    assert main(["monte-carlo", "--out", str(out), "--quick", "--arms", "3"]) == 0
    csv = out / "8_monte_carlo" / "samples.csv"
    data = np.loadtxt(csv, delimiter=",", ndmin=2, **_skip_header(csv))
    assert data.shape[0] == 3 and list(data[:, 1]) == [0, 1, 2]
    section = (out / "summary.md").read_text()
    assert "on 3 arms sampled" in section
    bound = _number(r"every run finished \(so fewer than ([\d.]+) % of such arms diverge, at 95 % confidence\)", section)
    assert abs(bound - 100 * (1 - 0.05 ** (1 / 3))) < 0.5
    arms_per_cpu = _number(r"s of CPU time in this process and its workers \(([\d.]+) arms per CPU-second", section)
    assert 0 < arms_per_cpu < 1000
    capsys.readouterr()


def test_the_arms_are_refused_by_name_when_not_a_whole_number_above_zero(tmp_path, capsys):
    for bad in ["0", "-3", "2.5", "many", "1e3", ""]:
        with pytest.raises(SystemExit) as e:
            main(["monte-carlo", "--out", str(tmp_path / "x"), "--arms", bad])
        err = capsys.readouterr().err
        assert e.value.code == 2 and f"--arms: expected a whole number >= 1 (the sampled arms of scenario 8), got {bad!r}" in err, err
    with pytest.raises(SystemExit) as e:
        main(["scenarios", "--out", str(tmp_path / "x"), "--arms", str(2**63 + 1)])
    assert e.value.code == 2 and "--arms: expected at most 2**63 arms" in capsys.readouterr().err
    # Only the commands that run the Monte Carlo take it.
    with pytest.raises(SystemExit) as e:
        main(["smolt-tank", "--out", str(tmp_path / "x"), "--arms", "5"])
    assert e.value.code == 2 and "unrecognized arguments: --arms 5" in capsys.readouterr().err
    assert not (tmp_path / "x").exists()  # refused before anything ran
    for bad, error in [(0, ValueError), (-2, ValueError), (2.0, TypeError), (True, TypeError), ("5", TypeError)]:
        with pytest.raises(error, match=r"arms: expected an integer >= 1 \(the sampled arms of scenario 8\) or None \(its default\), got"):
            scenarios.Settings(arms=bad)
    assert scenarios.Settings(arms=np.int64(4)).arms == 4


def test_the_keep_out_scenario_refuses_the_target_behind_the_wall_and_keeps_its_clearance(quick_run):
    summary = (quick_run / "summary.md").read_text()
    folder = quick_run / "9_keep_out"
    assert (folder / "keep_out.png").is_file() and (folder / "clearance.csv").is_file()
    assert "without a clearance the solver reaches it" in summary
    assert "it is refused: converged = False" in summary
    assert "no sample closer" in summary and "stops short" in summary and "'tank floor'" in summary
    # The clearance along the motion, read back: every sample keeps the 2 cm asked, obstacles and self.
    data = np.loadtxt(folder / "clearance.csv", delimiter=",", **_skip_header(folder / "clearance.csv"))
    assert data.shape[0] > 100 and data[:, 1:].min() >= 0.02
    # Over the wire: the virtual arm held at its 5 mm margin from the box, flagged with the box's id.
    assert "| COLLISION FLAG (0xAF) | type obstacle, obstacle id 0xa5" in summary
    held = float(re.search(r"arm to the box at the end \(computed from the reported joints\) \| ([0-9.]+) mm", summary).group(1))
    assert 5.0 - 0.01 <= held < 5.0 + 2.0, held


def test_the_optimal_pick_up_spends_less_effort_than_the_line_and_replays_in_simulate(quick_run):
    summary = (quick_run / "summary.md").read_text()
    section = summary[summary.index("## 10. Optimal pick-up") :]
    line, optimised = (float(x) for x in re.search(r"\| effort \(A²·s\) \| ([0-9.]+) \| \*\*([0-9.]+)\*\*", section).groups())
    assert 0 < optimised < 0.9 * line, (optimised, line)
    agreement = float(re.search(r"the states agree with the optimiser's to ([0-9.e+-]+) rad", section).group(1))
    assert agreement < 1e-6
    # Tracked at 1 kHz the saving holds.
    plan, tracked_line = (float(x) for x in re.search(r"the plan costs ([0-9.]+) A²·s .* the line ([0-9.]+) ", section).groups())
    assert plan < 0.9 * tracked_line, (plan, tracked_line)
    # The CSV's torques stay within the effort limits and its last state is the goal's.
    csv = quick_run / "10_optimal_pick_up" / "optimal_pick_up.csv"
    data = np.loadtxt(csv, delimiter=",", skiprows=1)
    assert data.shape[1] == 1 + 6 + 6 + 1 and np.all(np.diff(data[:, -1]) >= 0)
    robot = bravo7.Robot.bravo7()
    assert np.all(np.abs(data[:, 7:13]) <= robot.effort_limit)
