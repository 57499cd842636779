"""bravo7 next to MuJoCo on the same model (a bravo7 preset exported with `to_mjcf`), same inputs,
one run; prints ns per call and the ratios.

    taskset -c 1 .venv/bin/python bench/mujoco_benchmark.py [--preset bravo7] [--repeats 15]

Both from Python, in air, joint friction off (the model both sides compute, checked equal before
timing). Per call: one pass over a pool of K = 1000 distinct random states, timeit, median of
`repeats` measurements (gc off). MuJoCo's inputs are written into its MjData (`qpos[:] = q`, ...),
which is part of what a call costs from Python; its position and velocity stages are what its
`mj_rne` and `mj_crb` need first, so they are timed with them:
- inverse dynamics: `mj_inverse` (all stages, passive and constraint included), and the bare
  `mj_kinematics + mj_comPos + mj_comVel + mj_rne(flg_acc=1)`, against `robot.rnea(q, qd, qdd)`;
- mass matrix: `mj_kinematics + mj_comPos + mj_crb + mj_fullM` against `robot.mass_matrix(q)`.
bravo7's batch calls (`robot.rnea(Q, V, A)`, `robot.mass_matrix(Q)`, per state) are set against the
same MuJoCo loops: MuJoCo's Python API has no batched inverse dynamics or mass matrix.
"""

from __future__ import annotations

import argparse
import statistics
import timeit

import mujoco
import numpy as np

import bravo7

K = 1000


def bench(stmt: str, g: dict, calls_per_pass: int, repeats: int, target_s: float = 0.25) -> float:
    """Median ns per call over `repeats` measurements of ~target_s each."""
    t = timeit.Timer(stmt, globals=g)
    one = min(t.repeat(repeat=3, number=1))
    number = max(1, int(target_s / max(one, 1e-9)))
    raw = t.repeat(repeat=repeats, number=number)
    return statistics.median(x / (number * calls_per_pass) * 1e9 for x in raw)


def full_mass(model, data, out):
    if hasattr(data, "qM"):  # MuJoCo 3.x
        mujoco.mj_fullM(model, out, data.qM)
    else:  # 4.x
        mujoco.mj_fullM(model, data, out)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--preset", default="bravo7", choices=bravo7.PRESETS)
    parser.add_argument("--repeats", type=int, default=15)
    args = parser.parse_args()

    robot = bravo7.Robot.preset(args.preset)
    robot.set_medium("air")
    robot.set_friction_enabled(False)
    model = mujoco.MjModel.from_xml_string(robot.to_mjcf())
    # The export's collision pairs off: bravo7's dynamics have no contact (and the timings stay those
    # of the dynamics alone, as BENCHMARKS.md measured them before the collision geoms were written).
    model.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONTACT
    data = mujoco.MjData(model)
    n = robot.dof
    rng = np.random.default_rng(2026)
    lo = np.where(np.isfinite(robot.lower), robot.lower, -np.pi)
    hi = np.where(np.isfinite(robot.upper), robot.upper, np.pi)
    Q = rng.uniform(lo, hi, size=(K, n))
    V = rng.uniform(-2, 2, size=(K, n))
    A = rng.uniform(-5, 5, size=(K, n))
    M = np.zeros((n, n))
    tau = np.zeros(n)

    # Same model, same inputs: check before timing.
    for q, v, a in zip(Q[:50], V[:50], A[:50]):
        data.qpos[:], data.qvel[:], data.qacc[:] = q, v, a
        mujoco.mj_inverse(model, data)
        assert np.linalg.norm(data.qfrc_inverse - robot.rnea(q, v, a)) < 1e-9 * np.linalg.norm(data.qfrc_inverse)
        full_mass(model, data, M)
        assert np.linalg.norm(M - robot.mass_matrix(q)) < 1e-9 * np.linalg.norm(M)

    g = dict(mj=mujoco, m=model, d=data, robot=robot, Q=Q, V=V, A=A, M=M, tau=tau, fullM=full_mass, zip=zip)
    cases = {
        "mujoco mj_inverse": "for q, v, a in zip(Q, V, A):\n  d.qpos[:] = q; d.qvel[:] = v; d.qacc[:] = a; mj.mj_inverse(m, d)",
        "mujoco kinematics+comPos+comVel+mj_rne": (
            "for q, v, a in zip(Q, V, A):\n  d.qpos[:] = q; d.qvel[:] = v; d.qacc[:] = a\n"
            "  mj.mj_kinematics(m, d); mj.mj_comPos(m, d); mj.mj_comVel(m, d); mj.mj_rne(m, d, 1, tau)"
        ),
        "bravo7 robot.rnea(q, qd, qdd)": "for q, v, a in zip(Q, V, A): robot.rnea(q, v, a)",
        "bravo7 robot.rnea(Q, V, A) batch": "robot.rnea(Q, V, A)",
        "mujoco kinematics+comPos+mj_crb+mj_fullM": (
            "for q in Q:\n  d.qpos[:] = q; mj.mj_kinematics(m, d); mj.mj_comPos(m, d); mj.mj_crb(m, d); fullM(m, d, M)"
        ),
        "bravo7 robot.mass_matrix(q)": "for q in Q: robot.mass_matrix(q)",
        "bravo7 robot.mass_matrix(Q) batch": "robot.mass_matrix(Q)",
        # What MuJoCo's Python loops spend before any dynamics: the loop and the three input writes.
        "mujoco loop + input writes only": "for q, v, a in zip(Q, V, A):\n  d.qpos[:] = q; d.qvel[:] = v; d.qacc[:] = a",
    }
    ns = {}
    print(f"bravo7 {bravo7.__version__}, MuJoCo {mujoco.__version__}, preset {args.preset!r} (air, no friction), K = {K}")
    for name, stmt in cases.items():
        ns[name] = bench(stmt, g, K, args.repeats)
        print(f"  {name:44s} {ns[name]:9.1f} ns per state")
    print("ratios (bravo7 / MuJoCo):")
    for ours, theirs in [
        ("bravo7 robot.rnea(q, qd, qdd)", "mujoco mj_inverse"),
        ("bravo7 robot.rnea(q, qd, qdd)", "mujoco kinematics+comPos+comVel+mj_rne"),
        ("bravo7 robot.rnea(Q, V, A) batch", "mujoco kinematics+comPos+comVel+mj_rne"),
        ("bravo7 robot.mass_matrix(q)", "mujoco kinematics+comPos+mj_crb+mj_fullM"),
        ("bravo7 robot.mass_matrix(Q) batch", "mujoco kinematics+comPos+mj_crb+mj_fullM"),
    ]:
        print(f"  {ours:36s} / {theirs:44s} {ns[ours] / ns[theirs]:.2f}")


if __name__ == "__main__":
    main()
