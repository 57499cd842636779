"""The IK keywords' defaults have one source, the core's ``IkOptions::default()``: what the stubs
(``_bravo7.pyi``), the text signatures (``help()``, ``inspect``) and the core's own field docs say
must be what the core gives (``Robot._ik_defaults()``), and what a call without the keywords does.
A change of a core default fails here until every copy says the same."""

import ast
import inspect
import pathlib
import re

import numpy as np
import pytest

import bravo7
from conftest import random_q

ROOT = pathlib.Path(__file__).resolve().parents[2]
STUBS = ROOT / "python" / "bravo7" / "_bravo7.pyi"
CORE_OPTIONS = ROOT / "crates" / "bravo7-core" / "src" / "ik" / "options.rs"

# The keywords of each IK method that are solver options (the rest, e.g. `attempts`, belong to the
# method). `mask`, `weights` and `clearance` default to None, meaning the core's default (for
# `clearance`, None itself: no clearance asked).
OPTIONS = {
    "ik": ["position_tolerance", "orientation_tolerance", "max_iterations", "max_restarts", "candidates", "seed"],
    "ik_batch": ["position_tolerance", "orientation_tolerance", "max_iterations", "max_restarts", "candidates", "seed"],
    "ik_all": ["position_tolerance", "orientation_tolerance", "max_iterations", "seed"],
}
NONE_MEANS_CORE = ["mask", "weights", "clearance"]
# `cartesian_line` solves its samples by IK with the core's options except these two tolerances,
# keywords of its own with the same defaults (written out in crates/bravo7-py/src/sim.rs).
TOLERANCES_ONLY = {"cartesian_line": ["position_tolerance", "orientation_tolerance"]}


@pytest.fixture(scope="module")
def core():
    return bravo7.Robot._ik_defaults()


def stub_defaults(method):
    """Keyword → default of `Robot.<method>` in the stubs, read with `ast` (no import)."""
    tree = ast.parse(STUBS.read_text())
    robot = next(n for n in tree.body if isinstance(n, ast.ClassDef) and n.name == "Robot")
    f = next(n for n in robot.body if isinstance(n, ast.FunctionDef) and n.name == method)
    a = f.args
    positional = a.posonlyargs + a.args
    out = {arg.arg: ast.literal_eval(d) for arg, d in zip(positional[len(positional) - len(a.defaults) :], a.defaults)}
    out.update({arg.arg: ast.literal_eval(d) for arg, d in zip(a.kwonlyargs, a.kw_defaults) if d is not None})
    return out


def test_the_core_gives_every_option_default(core):
    assert set(core) == {k for ks in OPTIONS.values() for k in ks} | set(NONE_MEANS_CORE)
    assert len(core["mask"]) == 6 and len(core["weights"]) == 6


@pytest.mark.parametrize("method", sorted(OPTIONS) + sorted(TOLERANCES_ONLY))
def test_the_stubs_say_the_core_defaults(core, method):
    stub = stub_defaults(method)
    for key in OPTIONS.get(method) or TOLERANCES_ONLY[method]:
        assert key in stub, f"{method}: {key} has no default in the stubs"
        assert stub[key] == core[key] and type(stub[key]) is type(core[key]), f"{method}: stub {key}={stub[key]!r}, core {core[key]!r}"
    for key in NONE_MEANS_CORE if method in OPTIONS else []:
        assert stub[key] is None, f"{method}: stub {key}={stub[key]!r}, expected None (the core's default)"


@pytest.mark.parametrize("method", sorted(OPTIONS) + sorted(TOLERANCES_ONLY))
def test_the_text_signatures_say_the_core_defaults(core, method):
    parameters = inspect.signature(getattr(bravo7.Robot, method)).parameters
    for key in OPTIONS.get(method) or TOLERANCES_ONLY[method]:
        default = parameters[key].default
        assert default == core[key] and type(default) is type(core[key]), f"{method}: signature {key}={default!r}, core {core[key]!r}"
    for key in NONE_MEANS_CORE if method in OPTIONS else []:
        assert parameters[key].default is None


def test_the_core_field_docs_say_the_core_defaults(core):
    """`IkOptions`'s field docs in the Rust core state each default: "(default X)"."""
    if not CORE_OPTIONS.is_file():
        pytest.skip(f"{CORE_OPTIONS} not in this checkout")
    text = CORE_OPTIONS.read_text()
    struct = text[text.index("pub struct IkOptions") : text.index("impl Default for IkOptions")]
    documented = {}
    doc = ""
    for line in struct.splitlines():
        line = line.strip()
        if line.startswith("///"):
            doc += " " + line[3:].strip()
        elif m := re.match(r"pub (\w+):", line):
            said = re.search(r"\(default ([^;)]+)", doc)
            assert said, f"IkOptions::{m.group(1)}: no '(default ...)' in its docs"
            documented[m.group(1)] = said.group(1).strip()
            doc = ""
    assert set(documented) == set(core)
    for key, said in documented.items():
        if key == "mask":
            assert said == "all" and core[key] == [True] * 6, f"mask: docs '{said}', core {core[key]}"
        elif key == "clearance":
            assert said == "None" and core[key] is None, f"clearance: docs '{said}', core {core[key]}"
        elif key == "weights":
            assert [float(said)] * 6 == core[key], f"weights: docs '{said}', core {core[key]}"
        else:
            assert float(said) == core[key], f"{key}: docs '{said}', core {core[key]}"


def test_calls_without_the_keywords_use_the_core_defaults(core):
    """Leaving the keywords out equals passing the core's defaults (mask and weights included), on
    targets that need restarts, so that the restart keywords matter too."""
    robot = bravo7.Robot.bravo7()
    targets = robot.fk(random_q(robot, np.random.default_rng(8), 60))
    explicit = {k: core[k] for k in OPTIONS["ik_batch"] + NONE_MEANS_CORE}
    implicit = robot.ik_batch(targets)
    given = robot.ik_batch(targets, **explicit)
    for a, b in zip(implicit, given):
        np.testing.assert_array_equal(a, b)
    # Some of these targets restart, and a different seed changes their answers: the comparison
    # above would see a default that differed.
    other = robot.ik_batch(targets, **{**explicit, "seed": core["seed"] + 1})
    assert not np.array_equal(other[0], given[0])
    single = robot.ik(targets[0])
    single_given = robot.ik(targets[0], **explicit)
    np.testing.assert_array_equal(single.q, single_given.q)
    assert (single.iterations, single.restarts) == (single_given.iterations, single_given.restarts)
    explicit_all = {k: core[k] for k in OPTIONS["ik_all"] + NONE_MEANS_CORE}
    np.testing.assert_array_equal(robot.ik_all(targets[0], attempts=5), robot.ik_all(targets[0], attempts=5, **explicit_all))
