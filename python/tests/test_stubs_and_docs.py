"""The hand-written stubs match the compiled module; the README's and docstrings' examples run."""

import doctest
import pathlib
import re
import subprocess
import sys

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
