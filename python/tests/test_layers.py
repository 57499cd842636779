"""The import pictures (scripts/check_layers.py): the Rust crates' and the Python package's; no
circle, no arrow up, no module on no floor."""

import json
import pathlib
import runpy
import subprocess
import sys
import textwrap

import pytest

SCRIPT = pathlib.Path(__file__).resolve().parents[2] / "scripts" / "check_layers.py"


def test_the_crates_and_the_package_have_no_circle_and_no_arrow_up():
    done = subprocess.run([sys.executable, str(SCRIPT)], capture_output=True, text=True)
    assert done.returncode == 0, done.stdout + done.stderr
    assert "no circle, no arrow up" in done.stdout
    assert "imports of python/bravo7" in done.stdout


def test_the_check_sees_an_arrow_up_and_a_circle():
    check = runpy.run_path(str(SCRIPT))
    assert check["violations"]({("model", "dynamics"): "model/x.rs"}) == ["model -> dynamics (model/x.rs): an arrow up"]
    circle = check["violations"]({("math", "random"): "a", ("random", "math"): "b"})
    assert len(circle) == 2 and all("circle" in c for c in circle)
    assert check["violations"]({("kinematics", "model"): "k.rs"}) == []


def write_package(root: pathlib.Path, files: dict) -> pathlib.Path:
    for name, text in files.items():
        path = root / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(textwrap.dedent(text))
    return root


def python_check(root, floors):
    check = runpy.run_path(str(SCRIPT))
    return check["python_violations"](check["python_modules"](root), check["python_edges"](root), floors), check


def test_the_python_check_passes_a_package_that_keeps_its_floors(tmp_path):
    pkg = write_package(
        tmp_path / "pkg",
        {
            "__init__.py": "from ._ext import Thing\n",
            "_ext.pyi": "class Thing: ...\n",
            "low.py": "from . import Thing\nimport pkg._ext\n",
            "high.py": "from .low import f\nfrom pkg import low\n\ndef later():\n    from .sub import x\n",
            "sub/__init__.py": "from .x import g\n",
            "sub/x.py": "from ..low import f\nfrom . import y\n",
            "sub/y.py": "import numpy\n",
        },
    )
    bad, check = python_check(pkg, [["_ext"], ["__init__"], ["low"], ["sub"], ["high"]])
    assert bad == []
    edges = check["python_edges"](pkg)
    # What each form of import resolves to: the module when the name is one, else the package.
    assert ("low", "__init__") in edges and ("low", "_ext") in edges and ("__init__", "_ext") in edges
    assert ("high", "low") in edges and ("high", "sub.x") in edges  # the last one inside a function
    assert ("sub", "sub.x") in edges and ("sub.x", "low") in edges and ("sub.x", "sub.y") in edges
    assert not any(b == "numpy" for _, b in edges)


def test_the_python_check_reports_an_arrow_up_a_circle_and_a_module_on_no_floor(tmp_path):
    pkg = write_package(
        tmp_path / "pkg",
        {
            "__init__.py": "",
            "low.py": "def f():\n    from . import high  # an arrow up, inside a function\n",
            "high.py": "from .low import f\n",
            "a.py": "from .b import g\n",
            "b.py": "import pkg.c\n",
            "c.py": "def g():\n    from pkg import a  # closes a -> b -> c -> a\n",
            "stray.py": "from . import low\n",
            "typed.py": "from typing import TYPE_CHECKING\n\nif TYPE_CHECKING:\n    from .high import f  # a type's arrow is an arrow\n",
            "sub/__init__.py": "from .x import g\n",
            "sub/x.py": "from .. import a  # sub sits below a: an arrow up\n",
        },
    )
    bad, _ = python_check(pkg, [["__init__"], ["low", "typed"], ["sub"], ["a", "b", "c"], ["high"]])
    assert "stray (stray.py): module not on any floor; add stray to PYTHON_FLOORS" in bad
    assert "typed -> high (typed.py:4): an arrow up (floor 1 to floor 4)" in bad
    assert "low -> high (low.py:2): an arrow up (floor 1 to floor 4)" in bad
    assert "sub.x -> a (sub/x.py:1): an arrow up (floor 2 to floor 3)" in bad
    circle = [line for line in bad if "a circle" in line]
    assert circle == [
        "a -> b (a.py:1): a circle (a, b, c)",
        "b -> c (b.py:1): a circle (a, b, c)",
        "c -> a (c.py:2): a circle (a, b, c)",
    ]
    assert len(bad) == 7, bad  # the edges that keep the floors (high -> low, stray's) are not reported


def test_the_python_check_sees_a_circle_inside_a_subpackage_and_an_import_of_no_module(tmp_path):
    pkg = write_package(
        tmp_path / "pkg",
        {
            "__init__.py": "",
            "sub/__init__.py": "from .x import f\nSHARED = 1\n",
            "sub/x.py": "from . import SHARED  # the subpackage's __init__, which imports x\n",
            "top.py": "from pkg.ghost import thing\n",
        },
    )
    bad, _ = python_check(pkg, [["__init__"], ["sub"], ["top"]])
    assert bad == [
        "ghost (imported by top at top.py:1): module not on any floor; add ghost to PYTHON_FLOORS",
        "sub -> sub.x (sub/__init__.py:1): a circle (sub, sub.x)",
        "sub.x -> sub (sub/x.py:1): a circle (sub, sub.x)",
    ]


def test_the_python_floors_name_every_module_of_the_package():
    check = runpy.run_path(str(SCRIPT))
    modules = check["python_modules"](check["PACKAGE"])
    floored = {m for ms in check["PYTHON_FLOORS"] for m in ms}
    # The codec, the client, the virtual arm and the re-exporting reach on floors in that order.
    floor = {m: k for k, ms in enumerate(check["PYTHON_FLOORS"]) for m in ms}
    assert floor["_codec"] < floor["_client"] == floor["_virtual_arm"] < floor["reach"]
    assert floor["_smolt_tank"] < floor["montecarlo"] < floor["scenarios"] < floor["cli"]
    assert {check["unit_of"](m) for m in modules} <= floored
    assert {"_bravo7", "__init__", "_codec", "_client", "_virtual_arm", "reach", "identify", "identify._fit", "scenarios.smolt_tank"} <= set(modules)


# -- the package's modules in fresh interpreters --------------------------------------------------
def run_fresh(code: str) -> subprocess.CompletedProcess:
    # A new interpreter: what this one imported already cannot hide a circular import. PYTHONPATH
    # (where the package under test is) is inherited.
    return subprocess.run([sys.executable, "-c", textwrap.dedent(code)], capture_output=True, text=True, timeout=120)


def test_a_log_of_currents_becomes_torques_without_the_reach_module():
    # identify/_log.py takes the actuator table from the client; before the layering, the client
    # imported bravo7.reach, which imported the client back, and this failed with an ImportError
    # unless bravo7.reach had been imported first.
    done = run_fresh(
        """
        import json, sys
        import numpy as np
        import bravo7
        from bravo7.identify import Log

        t = np.arange(300) * 0.01
        six = np.tile([1.0, 2.0, 3.0, 4.0, 5.0, 6.0], (300, 1))
        four = np.tile([1.0, 2.0, 3.0, 4.0], (300, 1))
        out = dict(
            default=Log.from_arrays(t, np.zeros((300, 6)), current=six).tau[0].tolist(),
            robot=Log.from_arrays(t, np.zeros((300, 4)), current=four, robot=bravo7.Robot.bravo5_mk2()).tau[0].tolist(),
            name=Log.from_arrays(t, np.zeros((300, 4)), current=four, robot="bravo5_mk2").tau[0].tolist(),
            reach_imported="bravo7.reach" in sys.modules,
        )
        print(json.dumps(out))
        """
    )
    assert done.returncode == 0, done.stderr
    out = json.loads(done.stdout)
    assert out["reach_imported"] is False
    # Bravo 7 V2.0 (2022) Table 6, Kt [N·m/A] × gear ratio 120, actuators 1-6; Table 12 for the Bravo 5.
    bravo7_kt = [0.222 * 120, 0.222 * 120, 0.215 * 120, 0.215 * 120, 0.215 * 120, 0.209 * 120]
    bravo5_kt = [0.222 * 120, 0.222 * 120, 0.215 * 120, 0.209 * 120]
    assert out["default"] == pytest.approx([1.0 * bravo7_kt[0], 2.0 * bravo7_kt[1], 3.0 * bravo7_kt[2], 4.0 * bravo7_kt[3], 5.0 * bravo7_kt[4], 6.0 * bravo7_kt[5]], rel=1e-12)
    assert out["robot"] == pytest.approx([1.0 * bravo5_kt[0], 2.0 * bravo5_kt[1], 3.0 * bravo5_kt[2], 4.0 * bravo5_kt[3]], rel=1e-12)
    assert out["name"] == out["robot"]


def package_modules():
    check = runpy.run_path(str(SCRIPT))
    return sorted(m for m, path in check["python_modules"](check["PACKAGE"]).items() if path.suffix == ".py" and m not in ("__init__", "__main__"))


@pytest.mark.parametrize("module", package_modules())
def test_every_module_imports_first_in_a_fresh_interpreter(module):
    # Importing any one module first must work: a circle between modules fails only in some orders.
    done = run_fresh(f"import bravo7.{module}")
    assert done.returncode == 0, done.stderr
