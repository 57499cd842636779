"""The bravo7 command."""

import io
import subprocess
import sys
from contextlib import redirect_stderr, redirect_stdout

import numpy as np
import pytest

import bravo7
from bravo7 import cli


@pytest.mark.parametrize("model", bravo7.PRESETS)
def test_info_prints_tables_and_fk_at_q_d(model):
    out = io.StringIO()
    with redirect_stdout(out):
        assert cli.main(["info", "--model", model]) == 0
    text = out.getvalue()
    robot = bravo7.Robot.preset(model)
    assert "Joints" in text and "DH table" in text and "Bodies" in text
    for name in robot.joint_names:
        assert name in text
    # The thesis's q_d = [0, π/2, 0, 0, π/2, 0] for the six-joint arms, the table's zero for the
    # four-joint ones: written here, not taken from the command.
    q = np.array([0.0, np.pi / 2, 0.0, 0.0, np.pi / 2, 0.0]) if robot.dof == 6 else np.zeros(robot.dof)
    lines = text.splitlines()
    first = next(i for i, line in enumerate(lines) if line.startswith("Tool pose at")) + 1
    printed = np.array([[float(v) for v in line.strip().strip("[]").split()] for line in lines[first : first + 4]])
    assert np.abs(printed - robot.fk(q)).max() <= 5e-6  # printed to 5 decimals



def test_info_says_what_the_total_mass_counts_beside_the_manuals_figure():
    out = io.StringIO()
    with redirect_stdout(out):
        assert cli.main(["info", "--model", "bravo7_mk2"]) == 0
    text = out.getvalue()
    # V2.0 Table 2: bodies 0 (base, 1.85 kg) to 7 (jaws, 0.64 kg) sum to 10.95 kg; the manual says 9 kg.
    assert "total mass 10.950 kg" in text
    assert "all 8 bodies of V2.0's Table 2" in text and "fixed base housing (1.850 kg)" in text and "closed jaws (0.640 kg)" in text
    assert "9 kg in air, 4.5 kg in water" in text and "1.95 kg less than the bodies" in text and "not stated" in text

def test_thesis_info_shows_the_appendix_g_position():
    out = io.StringIO()
    with redirect_stdout(out):
        assert cli.main(["info", "--model", "thesis"]) == 0
    assert "0.24680" in out.getvalue() and "0.70610" in out.getvalue()


def test_console_script_runs():
    done = subprocess.run([sys.executable, "-m", "bravo7.cli", "info"], capture_output=True, text=True, check=True)
    assert "axis_g" in done.stdout


def test_unknown_model_is_rejected(capsys):
    with pytest.raises(SystemExit) as e:
        cli.main(["info", "--model", "nope"])
    assert e.value.code == 2 and "argument --model: invalid choice: 'nope'" in capsys.readouterr().err


def test_the_scenarios_offer_the_six_joint_models_only(capsys, tmp_path):
    # The scenarios' poses are the thesis's Bravo 7 poses: a four-joint arm is refused, by the command
    # line (its --model choices) and by Settings, with the reason, never a broadcasting error.
    with pytest.raises(SystemExit) as e:
        cli.main(["smolt-tank", "--out", str(tmp_path / "x"), "--model", "alpha5"])
    assert e.value.code == 2 and "invalid choice: 'alpha5'" in capsys.readouterr().err
    from bravo7 import scenarios

    with pytest.raises(ValueError, match=r"model: expected one of \['bravo7', 'bravo7_mk2', 'bravo7_mk2_ft'\].*got 'bravo5_mk2'"):
        scenarios.Settings(model="bravo5_mk2")
    assert all(bravo7.Robot.preset(m).dof == 6 for m in scenarios.SCENARIO_MODELS)


def test_a_subcommand_accepts_only_the_options_it_uses(capsys):
    # The smolt tank is water: --medium would be accepted and ignored.
    with pytest.raises(SystemExit) as e:
        cli.main(["smolt-tank", "--out", "x", "--medium", "air"])
    assert e.value.code == 2 and "unrecognized arguments: --medium air" in capsys.readouterr().err
    with pytest.raises(SystemExit) as e:
        cli.main(["workspace", "--out", "x", "--integrator", "rk4"])
    assert e.value.code == 2 and "unrecognized arguments: --integrator rk4" in capsys.readouterr().err
    with pytest.raises(SystemExit) as e:  # the Monte Carlo runs the smolt tank: water too
        cli.main(["monte-carlo", "--out", "x", "--medium", "air"])
    assert e.value.code == 2 and "unrecognized arguments: --medium air" in capsys.readouterr().err
    with pytest.raises(SystemExit) as e:
        cli.main(["workspace", "--help"])
    text = capsys.readouterr().out
    assert e.value.code == 0 and "--model" in text and "--quick" in text
    assert "--medium" not in text and "--integrator" not in text and "--dt" not in text
    with pytest.raises(SystemExit) as e:
        cli.main(["--version"])
    assert e.value.code == 0 and capsys.readouterr().out.strip() == f"bravo7 {bravo7.__version__}"


def test_an_output_folder_that_cannot_be_used_is_one_line_and_exit_2(tmp_path, capsys):
    full = tmp_path / "full"
    full.mkdir()
    (full / "summary.md").write_text("earlier results")
    assert cli.main(["workspace", "--out", str(full), "--quick"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "holds files already" in err and "--force" in err
    blocker = tmp_path / "a_file"
    blocker.write_text("")
    assert cli.main(["workspace", "--out", str(blocker / "sub"), "--quick"]) == 2
    assert "cannot be created" in capsys.readouterr().err
    assert cli.main(["workspace", "--out", str(blocker), "--quick"]) == 2
    assert "not a folder" in capsys.readouterr().err
    assert (full / "summary.md").read_text() == "earlier results"


def test_progress_goes_to_a_terminal_only(tmp_path, capsys):
    pytest.importorskip("matplotlib")
    assert cli.main(["workspace", "--out", str(tmp_path / "w"), "--quick"]) == 0
    assert "\r" not in capsys.readouterr().err  # stderr is not a terminal here


def test_a_closed_pipe_is_one_line_and_no_traceback():
    import subprocess
    import sys

    process = subprocess.Popen([sys.executable, "-m", "bravo7", "info"], stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    process.stdout.close()  # the reader is gone before the first line
    _, err = process.communicate(timeout=60)
    text = err.decode()
    assert process.returncode == 1 and "Traceback" not in text and text.strip() == "bravo7: the output was closed before everything was written"
    version = subprocess.run([sys.executable, "-m", "bravo7", "--version"], capture_output=True, text=True, timeout=60)
    assert version.returncode == 0 and version.stdout.strip() == f"bravo7 {bravo7.__version__}"


def test_virtual_arm_serves_every_preset_with_an_encoder_map_and_names_the_arm():
    out = io.StringIO()
    with redirect_stdout(out):
        assert cli.main(["virtual-arm", "--model", "alpha5", "--udp", "127.0.0.1:0", "--duration", "0.3", "--report-every", "10"]) == 0
    banner = out.getvalue().splitlines()[0]
    assert banner.startswith("virtual Alpha 5 (alpha5, fresh_water, 4 joints: devices 0x01..0x05) on udp 127.0.0.1:"), banner
    assert "real-time factor" in out.getvalue()
    # The physical arms, written out: every preset but the thesis's model, which has no encoder map
    # (no arm reads it), so neither a virtual arm nor the identification of a log can take it.
    physical = ["bravo7", "bravo7_mk2", "bravo7_mk2_ft", "bravo5_mk2", "alpha5"]
    assert cli.PHYSICAL_MODELS == physical
    assert all(bravo7.Robot.preset(name).encoder_map is not None for name in physical)
    assert bravo7.Robot.preset("thesis").encoder_map is None
    for command in (["virtual-arm", "--duration", "0.1"], ["identify", "log.csv", "--out", "x"]):
        err = io.StringIO()
        with pytest.raises(SystemExit) as e, redirect_stderr(err):
            cli.main(command + ["--model", "thesis"])
        assert e.value.code == 2 and "argument --model: invalid choice: 'thesis'" in err.getvalue()
