#!/usr/bin/env bash
# Every benchmark of BENCHMARKS.md in one run, pinned to core 1: Pinocchio C++ (../shared/peers),
# bravo7's criterion benches, and the Python side-by-side script. Needs the test venv (.venv with
# `pip install .[test]`); installs cmeel-eigen there for the C++ build (~4 minutes, once).
set -euo pipefail
cd "$(dirname "$0")/.."
venv=${BRAVO7_VENV:-.venv}
out=${1:-target/bench-results}
mkdir -p "$out"
"$venv/bin/python" -m pip install --quiet cmeel-eigen
[ -x "$out/bench_pin" ] || PYTHON="$venv/bin/python" bash ../shared/peers/build.sh "$out/bench_pin"
taskset -c 1 "$out/bench_pin" 1000000 5 1000 | tee "$out/pinocchio_cpp.txt"
# Pinocchio's computeJointTorqueRegressor, built the same way (header-only, -O3 -march=native).
if [ ! -x "$out/regressor_pin" ]; then
    prefix=$("$venv/bin/python" -c 'import sysconfig; print(sysconfig.get_paths()["purelib"])')/cmeel.prefix
    defs="-DNDEBUG -DBOOST_MPL_LIMIT_LIST_SIZE=30 -DBOOST_MPL_LIMIT_VECTOR_SIZE=30 -DBOOST_MPL_CFG_NO_PREPROCESSED_HEADERS -DBOOST_FUSION_INVOKE_MAX_ARITY=12"
    g++ -std=c++17 -O3 -march=native -w $defs -I"$prefix/include" -I"$prefix/include/eigen3" bench/regressor_pin.cpp -o "$out/regressor_pin"
fi
# Pinocchio's derivatives (computeRNEADerivatives, computeABADerivatives, computeMinverse), the same way.
if [ ! -x "$out/derivatives_pin" ]; then
    prefix=$("$venv/bin/python" -c 'import sysconfig; print(sysconfig.get_paths()["purelib"])')/cmeel.prefix
    defs="-DNDEBUG -DBOOST_MPL_LIMIT_LIST_SIZE=30 -DBOOST_MPL_LIMIT_VECTOR_SIZE=30 -DBOOST_MPL_CFG_NO_PREPROCESSED_HEADERS -DBOOST_FUSION_INVOKE_MAX_ARITY=12"
    g++ -std=c++17 -O3 -march=native -w $defs -I"$prefix/include" -I"$prefix/include/eigen3" bench/derivatives_pin.cpp -o "$out/derivatives_pin"
fi
# The core against Pinocchio by alternating runs, each side's best (robust to a shared machine).
cargo build --release --example core_timings --example water_cost --example derivative_timings
"$venv/bin/python" bench/core_vs_pinocchio.py --pin "$out/bench_pin" --core target/release/examples/core_timings | tee "$out/core_vs_pinocchio.txt"
taskset -c 1 target/release/examples/water_cost 300 | tee "$out/water_cost.txt"
OMP_NUM_THREADS=1 "$venv/bin/python" bench/derivatives_benchmark.py --pin "$out/derivatives_pin" --core target/release/examples/derivative_timings | tee "$out/derivatives.txt"
taskset -c 1 cargo bench --bench kinematics --bench dynamics --bench ik --bench sim -- --warm-up-time 1 --measurement-time 5 | tee "$out/criterion.txt"
OMP_NUM_THREADS=1 taskset -c 1 "$venv/bin/python" bench/compare_pinocchio.py --cpp "$out/pinocchio_cpp.txt" | tee "$out/compare.txt"
OMP_NUM_THREADS=1 taskset -c 1 "$venv/bin/python" bench/sim_benchmark.py | tee "$out/sim_python.txt"
taskset -c 1 "$venv/bin/python" bench/out_benchmark.py | tee "$out/out.txt"
OMP_NUM_THREADS=1 taskset -c 1 "$venv/bin/python" bench/identify_benchmark.py --cpp "$out/regressor_pin" | tee "$out/identify.txt"
OMP_NUM_THREADS=1 "$venv/bin/python" bench/clearance_benchmark.py | tee "$out/clearance.txt"
cargo run --quiet --release --example ik_clearance_stats | tee "$out/ik_clearance.txt"
# The trajectory optimiser against Crocoddyl's FDDP (optional: the script skips itself without crocoddyl,
# and fails, without stopping this runner, if the installed Crocoddyl computes other dynamics than
# bravo7's — as crocoddyl 3.2.1 does with pin 4.1.0; BENCHMARKS.md names a pairing that works).
OMP_NUM_THREADS=1 taskset -c 1 "$venv/bin/python" bench/optimize_crocoddyl.py | tee "$out/optimize_crocoddyl.txt" || echo "(bench/optimize_crocoddyl.py failed: see above)"
echo "(IK against the Robotics Toolbox: pip install roboticstoolbox-python, then taskset -c 1 $venv/bin/python bench/ik_benchmark.py)"
