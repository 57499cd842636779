// Pinocchio's computeJointTorqueRegressor timed in C++ on a model read from a text file (written by
// bench/identify_benchmark.py from Pinocchio's own parse of bravo7's URDF export, so both sides
// time the same model). Built like ../shared/peers/bench_pin.cpp: header-only, -O3 -march=native.
//
//   regressor_pin MODEL.txt [STATES=1000] [REPEATS=15]
//
// MODEL.txt: bench/pin_model_file.hpp's format. Prints the median time per call over REPEATS
// passes of STATES calls, and a self-check (Y · π against rnea).
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <random>
#include <vector>

#include <pinocchio/multibody.hpp>  // Pinocchio 4 layout
#include "pin_model_file.hpp"
#include <pinocchio/algorithm/regressor.hpp>
#include <pinocchio/algorithm/rnea.hpp>

using namespace pinocchio;
using Eigen::VectorXd;

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: regressor_pin MODEL.txt [STATES] [REPEATS]\n");
    return 2;
  }
  const long states = argc > 2 ? std::atol(argv[2]) : 1000;
  const int repeats = argc > 3 ? std::atoi(argv[3]) : 15;
  Model model;
  if (!read_model_file(argv[1], model)) return 2;
  const int n = model.nq;
  Data data(model);
  std::mt19937_64 rng(2024);
  std::uniform_real_distribution<double> angle(-3.14159, 3.14159), rate(-2.0, 2.0), accel(-5.0, 5.0);
  std::vector<VectorXd> Q(states), V(states), A(states);
  for (long k = 0; k < states; ++k) {
    Q[k] = VectorXd(n);
    V[k] = VectorXd(n);
    A[k] = VectorXd(n);
    for (int j = 0; j < n; ++j) {
      Q[k][j] = angle(rng);
      V[k][j] = rate(rng);
      A[k][j] = accel(rng);
    }
  }
  // Self-check: Y π = rnea.
  VectorXd pi(10 * n);
  for (int j = 0; j < n; ++j) pi.segment<10>(10 * j) = model.inertias[j + 1].toDynamicParameters();
  double worst = 0.0;
  for (long k = 0; k < std::min(states, 100L); ++k) {
    const Eigen::MatrixXd y = computeJointTorqueRegressor(model, data, Q[k], V[k], A[k]);
    const VectorXd tau = rnea(model, data, Q[k], V[k], A[k]);
    worst = std::max(worst, (y * pi - tau).cwiseAbs().maxCoeff());
  }
  double sink = 0.0;
  std::vector<double> times;
  for (int r = 0; r < repeats; ++r) {
    const auto t0 = std::chrono::steady_clock::now();
    for (long k = 0; k < states; ++k) {
      computeJointTorqueRegressor(model, data, Q[k], V[k], A[k]);
      sink += data.jointTorqueRegressor(0, 0);
    }
    const auto t1 = std::chrono::steady_clock::now();
    times.push_back(std::chrono::duration<double, std::nano>(t1 - t0).count() / states);
  }
  std::sort(times.begin(), times.end());
  std::printf("self-check: max |Y pi - rnea| = %.1e N*m\n", worst);
  std::printf("computeJointTorqueRegressor ns/call: %.1f (median of %d x %ld calls; sink %g)\n", times[times.size() / 2], repeats, states, sink);
  return 0;
}
