#include "tetherplan/util/checks.hpp"

#include <cmath>
#include <stdexcept>

namespace tetherplan {

void requireFinite(const double* values, std::size_t count, const std::string& what) {
  for (std::size_t i = 0; i < count; ++i) {
    if (!std::isfinite(values[i])) throw std::invalid_argument(what + " contains NaN or inf");
  }
}

void requireFiniteRows(const double* values, std::size_t rows, std::size_t cols, const std::string& what) {
  for (std::size_t i = 0; i < rows * cols; ++i) {
    if (!std::isfinite(values[i])) {
      throw std::invalid_argument(what + " row " + std::to_string(i / cols) + " contains NaN or inf");
    }
  }
}

void requireFiniteVector(const std::vector<double>& values, std::size_t size, const std::string& what) {
  if (values.size() != size) {
    throw std::invalid_argument(what + " needs " + std::to_string(size) + " values, got " +
                                std::to_string(values.size()));
  }
  requireFinite(values.data(), size, what);
}

void requirePositive(double value, const std::string& what) {
  if (!(value > 0.0) || !std::isfinite(value)) {
    throw std::invalid_argument(what + " must be a positive finite number, got " + std::to_string(value));
  }
}

RigidProblem rigidProblem(const double* m) {
  for (int i = 0; i < 16; ++i) {
    if (!std::isfinite(m[i])) return RigidProblem::NotFinite;
  }
  if (std::abs(m[12]) > 1e-9 || std::abs(m[13]) > 1e-9 || std::abs(m[14]) > 1e-9 || std::abs(m[15] - 1.0) > 1e-9) {
    return RigidProblem::BottomRow;
  }
  const Eigen::Matrix3d r = Eigen::Map<const Eigen::Matrix<double, 4, 4, Eigen::RowMajor>>(m).topLeftCorner<3, 3>();
  const double orth = (r.transpose() * r - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  if (!(orth <= kRigidTolerance) || r.determinant() < 0.0) return RigidProblem::NotRotation;
  return RigidProblem::None;
}

Eigen::Isometry3d rigidFromRowMajor(const double* m, const std::string& what) {
  switch (rigidProblem(m)) {
    case RigidProblem::NotFinite:
      throw std::invalid_argument(what + " contains NaN or inf");
    case RigidProblem::BottomRow:
      throw std::invalid_argument(what + " is not a rigid transform: bottom row must be 0 0 0 1");
    case RigidProblem::NotRotation:
      throw std::invalid_argument(what + " is not a rigid transform: its rotation is not "
                                         "orthonormal with determinant +1");
    case RigidProblem::None:
      break;
  }
  const Eigen::Matrix4d mat = Eigen::Map<const Eigen::Matrix<double, 4, 4, Eigen::RowMajor>>(m);
  Eigen::Isometry3d out = Eigen::Isometry3d::Identity();
  out.linear() = mat.topLeftCorner<3, 3>();
  out.translation() = mat.topRightCorner<3, 1>();
  return out;
}

}  // namespace tetherplan
