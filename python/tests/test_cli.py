"""The bravo7 command."""

import io
import subprocess
import sys
from contextlib import redirect_stdout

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
    x, _, z = robot.fk(cli.Q_D)[:3, 3]
    assert f"{x:9.5f}" in text and f"{z:9.5f}" in text


def test_thesis_info_shows_the_appendix_g_position():
    out = io.StringIO()
    with redirect_stdout(out):
        cli.main(["info", "--model", "thesis"])
    assert "0.24680" in out.getvalue() and "0.70610" in out.getvalue()


def test_console_script_runs():
    done = subprocess.run([sys.executable, "-m", "bravo7.cli", "info"], capture_output=True, text=True, check=True)
    assert "axis_g" in done.stdout


def test_unknown_model_is_rejected():
    with pytest.raises(SystemExit):
        cli.main(["info", "--model", "nope"])
