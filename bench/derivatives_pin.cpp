// Pinocchio's analytic derivatives timed in C++ on a model read from a text file (the format of
// bench/pin_model_file.hpp, written by bench/derivatives_benchmark.py from Pinocchio's own parse of
// bravo7's URDF export, so both sides time the same model). Built like ../shared/peers/bench_pin.cpp:
// header-only, -O3 -march=native.
//
//   derivatives_pin MODEL.txt [STATES=1000] [REPEATS=15]
//
// Prints, per call, the best time per call over REPEATS passes of STATES calls (q in ±π, v in ±2,
// a in ±5, seeded), and a self-check of computeRNEADerivatives against central differences of rnea.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <functional>
#include <random>
#include <vector>

#include <pinocchio/multibody.hpp>  // Pinocchio 4 layout
#include "pin_model_file.hpp"
#include <pinocchio/algorithm/aba.hpp>
#include <pinocchio/algorithm/aba-derivatives.hpp>
#include <pinocchio/algorithm/compute-all-terms.hpp>
#include <pinocchio/algorithm/rnea.hpp>
#include <pinocchio/algorithm/rnea-derivatives.hpp>

using namespace pinocchio;
using Eigen::MatrixXd;
using Eigen::VectorXd;

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: derivatives_pin MODEL.txt [STATES] [REPEATS]\n");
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
  std::vector<VectorXd> Q(states), V(states), A(states), T(states);
  for (long k = 0; k < states; ++k) {
    Q[k] = VectorXd(n);
    V[k] = VectorXd(n);
    A[k] = VectorXd(n);
    for (int j = 0; j < n; ++j) {
      Q[k][j] = angle(rng);
      V[k][j] = rate(rng);
      A[k][j] = accel(rng);
    }
    T[k] = rnea(model, data, Q[k], V[k], A[k]);
  }
  // Self-check: dtau/dq against central differences of rnea.
  double worst = 0.0;
  for (long k = 0; k < std::min(states, 50L); ++k) {
    computeRNEADerivatives(model, data, Q[k], V[k], A[k]);
    const MatrixXd dq = data.dtau_dq;
    for (int j = 0; j < n; ++j) {
      VectorXd qp = Q[k], qm = Q[k];
      qp[j] += 1e-6;
      qm[j] -= 1e-6;
      const VectorXd tp = rnea(model, data, qp, V[k], A[k]);
      const VectorXd tm = rnea(model, data, qm, V[k], A[k]);
      worst = std::max(worst, ((tp - tm) / 2e-6 - dq.col(j)).cwiseAbs().maxCoeff());
    }
  }
  std::printf("self-check: max |dtau_dq - central differences| = %.1e\n", worst);
  double sink = 0.0;
  const std::vector<std::pair<const char*, std::function<void(long)>>> calls = {
      {"rnea", [&](long k) { rnea(model, data, Q[k], V[k], A[k]); sink += data.tau[0]; }},
      {"aba", [&](long k) { aba(model, data, Q[k], V[k], T[k]); sink += data.ddq[0]; }},
      {"computeRNEADerivatives", [&](long k) { computeRNEADerivatives(model, data, Q[k], V[k], A[k]); sink += data.dtau_dq(0, 0); }},
      {"computeABADerivatives", [&](long k) { computeABADerivatives(model, data, Q[k], V[k], T[k]); sink += data.ddq_dq(0, 0); }},
      {"computeMinverse", [&](long k) { computeMinverse(model, data, Q[k]); sink += data.Minv(0, 0); }},
  };
  for (const auto& [name, call] : calls) {
    double best = 1e300;
    for (int r = 0; r < repeats; ++r) {
      const auto t0 = std::chrono::steady_clock::now();
      for (long k = 0; k < states; ++k) call(k);
      const auto t1 = std::chrono::steady_clock::now();
      best = std::min(best, std::chrono::duration<double, std::nano>(t1 - t0).count() / states);
    }
    std::printf("%s %.1f\n", name, best);
  }
  std::printf("(sink %g)\n", sink);
  return 0;
}
