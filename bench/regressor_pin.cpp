// Pinocchio's computeJointTorqueRegressor timed in C++ on a model read from a text file (written by
// bench/identify_benchmark.py from Pinocchio's own parse of bravo7's URDF export, so both sides
// time the same model). Built like ../shared/peers/bench_pin.cpp: header-only, -O3 -march=native.
//
//   regressor_pin MODEL.txt [STATES=1000] [REPEATS=15]
//
// MODEL.txt: the joint count n, then per joint one line: parent, the placement (x y z, then the
// rotation row-major), mass, COM (x y z), inertia about the COM (xx xy yy xz yz zz). Every joint
// revolute about its z axis. Prints the median time per call over REPEATS passes of STATES calls,
// and a self-check (Y · π against rnea).
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <random>
#include <vector>

#include <pinocchio/multibody.hpp>  // Pinocchio 4 layout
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
  std::ifstream in(argv[1]);
  int n = 0;
  in >> n;
  Model model;
  for (int j = 0; j < n; ++j) {
    int parent;
    Eigen::Vector3d p, c;
    Eigen::Matrix3d r;
    double m, xx, xy, yy, xz, yz, zz;
    in >> parent >> p[0] >> p[1] >> p[2];
    for (int k = 0; k < 9; ++k) in >> r(k / 3, k % 3);
    in >> m >> c[0] >> c[1] >> c[2] >> xx >> xy >> yy >> xz >> yz >> zz;
    if (!in) {
      std::fprintf(stderr, "malformed model file at joint %d\n", j + 1);
      return 2;
    }
    const JointIndex id = model.addJoint(parent, JointModelRZ(), SE3(r, p), "joint" + std::to_string(j + 1));
    Symmetric3 inertia(xx, xy, yy, xz, yz, zz);
    model.appendBodyToJoint(id, Inertia(m, c, inertia), SE3::Identity());
  }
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
