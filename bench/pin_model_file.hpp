// The model file the C++ timing programs read (bench/regressor_pin.cpp, bench/derivatives_pin.cpp),
// written by bench/identify_benchmark.py and bench/derivatives_benchmark.py from Pinocchio's own
// parse of bravo7's URDF export, so that both sides time the same model.
//
// Format: the joint count n, then per joint one line: parent, the placement (x y z, then the
// rotation row-major), mass, COM (x y z), inertia about the COM (xx xy yy xz yz zz). Every joint
// revolute about its z axis.
#pragma once

#include <cstdio>
#include <fstream>
#include <string>

#include <pinocchio/multibody.hpp>  // Pinocchio 4 layout

// Reads `path` into `model` (joints "joint1".."jointN"); false, with a line on stderr, when the file
// cannot be read or is malformed.
inline bool read_model_file(const char* path, pinocchio::Model& model) {
  using namespace pinocchio;
  std::ifstream in(path);
  int n = 0;
  in >> n;
  if (!in || n <= 0) {
    std::fprintf(stderr, "%s: expected a joint count on the first line\n", path);
    return false;
  }
  for (int j = 0; j < n; ++j) {
    int parent;
    Eigen::Vector3d p, c;
    Eigen::Matrix3d r;
    double m, xx, xy, yy, xz, yz, zz;
    in >> parent >> p[0] >> p[1] >> p[2];
    for (int k = 0; k < 9; ++k) in >> r(k / 3, k % 3);
    in >> m >> c[0] >> c[1] >> c[2] >> xx >> xy >> yy >> xz >> yz >> zz;
    if (!in) {
      std::fprintf(stderr, "%s: malformed model file at joint %d\n", path, j + 1);
      return false;
    }
    const JointIndex id = model.addJoint(parent, JointModelRZ(), SE3(r, p), "joint" + std::to_string(j + 1));
    model.appendBodyToJoint(id, Inertia(m, c, Symmetric3(xx, xy, yy, xz, yz, zz)), SE3::Identity());
  }
  return true;
}
