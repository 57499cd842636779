"""The core's import picture (scripts/check_layers.py): no circle, no arrow up."""

import pathlib
import runpy
import subprocess
import sys

SCRIPT = pathlib.Path(__file__).resolve().parents[2] / "scripts" / "check_layers.py"


def test_the_core_has_no_circle_and_no_arrow_up():
    done = subprocess.run([sys.executable, str(SCRIPT)], capture_output=True, text=True)
    assert done.returncode == 0, done.stdout + done.stderr
    assert "no circle, no arrow up" in done.stdout


def test_the_check_sees_an_arrow_up_and_a_circle():
    check = runpy.run_path(str(SCRIPT))
    assert check["violations"]({("model", "dynamics"): "model/x.rs"}) == ["model -> dynamics (model/x.rs): an arrow up"]
    circle = check["violations"]({("math", "random"): "a", ("random", "math"): "b"})
    assert len(circle) == 2 and all("circle" in c for c in circle)
    assert check["violations"]({("kinematics", "model"): "k.rs"}) == []
