"""The hand-written stubs match the compiled module; the README's and docstrings' examples run."""

import doctest
import pathlib
import re
import subprocess
import sys

import numpy as np
import pytest

import bravo7

ROOT = pathlib.Path(__file__).resolve().parents[2]


def test_stubs_match_the_module():
    pytest.importorskip("mypy")
    done = subprocess.run(
        [sys.executable, "-m", "mypy.stubtest", "bravo7._bravo7", "--ignore-missing-stub"],
        capture_output=True,
        text=True,
    )
    assert done.returncode == 0, done.stdout + done.stderr


def test_the_pure_python_modules_type_check_against_the_stubs():
    pytest.importorskip("mypy")
    package = ROOT / "python" / "bravo7"
    done = subprocess.run(
        [sys.executable, "-m", "mypy", "--ignore-missing-imports", "--no-incremental", str(package)],
        capture_output=True,
        text=True,
    )
    assert done.returncode == 0, done.stdout + done.stderr


def test_package_docstring_examples():
    failures, tried = doctest.testmod(bravo7, verbose=False)
    assert tried > 0 and failures == 0


def test_readme_python_examples_run():
    text = (ROOT / "README.md").read_text()
    blocks = re.findall(r"```python\n(.*?)```", text, flags=re.S)
    assert blocks, "the README has Python examples"
    for block in blocks:
        exec(compile(block, "README.md", "exec"), {})


@pytest.mark.parametrize("name", ["bravo7", "bravo7_mk2", "bravo7_mk2_ft"])
def test_the_readmes_first_example_holds_on_every_bravo7_preset_inside_its_limits(name):
    """The first example's kinematics, dynamics, IK and collision part with another Bravo 7 preset
    (joint 1 is [−6.3, 0] on MK1, [0, 6.3] on MK2): its example pose is inside that preset's limits."""
    text = (ROOT / "README.md").read_text()
    block = re.findall(r"```python\n(.*?)```", text, flags=re.S)[0]
    block = block[: block.index("# Simulation")].replace("bravo7.Robot.bravo7()", f"bravo7.Robot.preset({name!r})")
    namespace: dict = {}
    exec(compile(block, "README.md", "exec"), namespace)
    robot, q = bravo7.Robot.preset(name), namespace["q"]
    assert np.all((robot.lower < q) & (q < robot.upper)), (q, robot.lower, robot.upper)
