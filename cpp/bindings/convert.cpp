#include "convert.hpp"

#include <stdexcept>

#include "tetherplan/util/checks.hpp"

namespace tetherplan::bindings {

void requireShape(const Array& a, const std::vector<py::ssize_t>& shape, const std::string& what) {
  bool ok = a.ndim() == static_cast<py::ssize_t>(shape.size());
  for (size_t i = 0; ok && i < shape.size(); ++i) ok = shape[i] < 0 || a.shape(i) == shape[i];
  if (ok) return;
  std::string want = "(";
  for (size_t i = 0; i < shape.size(); ++i) {
    want += (i ? ", " : "") + (shape[i] < 0 ? std::string("N") : std::to_string(shape[i]));
  }
  throw std::invalid_argument(what + " must have shape " + want + (shape.size() == 1 ? ",)" : ")"));
}

const double* jointVector(const Array& q, int dof, const std::string& what) {
  if (q.ndim() != 1 || q.shape(0) != dof) {
    throw std::invalid_argument(what + " must have shape (" + std::to_string(dof) + ",)");
  }
  requireFinite(q.data(), static_cast<std::size_t>(dof), what);
  return q.data();
}

const double* jointRows(const Array& qs, int dof, const std::string& what, py::ssize_t rows) {
  requireShape(qs, {rows, dof}, what);
  requireFiniteRows(qs.data(), static_cast<std::size_t>(qs.shape(0)), static_cast<std::size_t>(dof), what);
  return qs.data();
}

std::vector<double> jointCopy(const Array& q, int dof, const std::string& what) {
  const double* p = jointVector(q, dof, what);
  return std::vector<double>(p, p + dof);
}

std::vector<std::vector<double>> rowsCopy(const Array& qs, int dof, const std::string& what, py::ssize_t rows) {
  const double* p = jointRows(qs, dof, what, rows);
  std::vector<std::vector<double>> out;
  for (py::ssize_t i = 0; i < qs.shape(0); ++i) out.emplace_back(p + i * dof, p + (i + 1) * dof);
  return out;
}

Eigen::Vector3d vec3(const Array& a, const std::string& what) { return Eigen::Vector3d(jointVector(a, 3, what)); }

Eigen::Vector3d shape3(const Array& a, const std::string& what) {
  requireShape(a, {3}, what);
  return Eigen::Vector3d(a.data());
}

Eigen::Isometry3d poseArg(const Array& a, const std::string& what) {
  requireShape(a, {4, 4}, what);
  return rigidFromRowMajor(a.data(), what);
}

std::vector<Eigen::Isometry3d> poseStack(const Array& a, const std::string& what, py::ssize_t count) {
  requireShape(a, {count, 4, 4}, what);
  std::vector<Eigen::Isometry3d> out;
  out.reserve(a.shape(0));
  for (py::ssize_t i = 0; i < a.shape(0); ++i) {
    out.push_back(rigidFromRowMajor(a.data() + 16 * i, what + "[" + std::to_string(i) + "]"));
  }
  return out;
}

Array vectorArray(const double* values, py::ssize_t n) {
  Array out(n);
  std::copy(values, values + n, out.mutable_data());
  return out;
}

void writeRowMajor(const Eigen::Isometry3d& pose, double* out) {
  Eigen::Map<Eigen::Matrix<double, 4, 4, Eigen::RowMajor>> target(out);
  target = pose.matrix();
}

void writePoints(const std::vector<Eigen::Vector3d>& points, double* out) {
  for (const Eigen::Vector3d& p : points) {
    for (int j = 0; j < 3; ++j) *out++ = p[j];
  }
}

Array poseArray(const Eigen::Isometry3d& pose) {
  Array out({4, 4});
  writeRowMajor(pose, out.mutable_data());
  return out;
}

Array poseStackArray(const std::vector<Eigen::Isometry3d>& poses) {
  Array out({static_cast<py::ssize_t>(poses.size()), py::ssize_t(4), py::ssize_t(4)});
  for (size_t i = 0; i < poses.size(); ++i) writeRowMajor(poses[i], out.mutable_data() + 16 * i);
  return out;
}

Array pointArray(const Eigen::Vector3d& point) { return vectorArray(point.data(), 3); }

Array pointsArray(const std::vector<Eigen::Vector3d>& points) {
  Array out({static_cast<py::ssize_t>(points.size()), py::ssize_t(3)});
  writePoints(points, out.mutable_data());
  return out;
}

Array rowsArray(const std::vector<std::vector<double>>& rows, int cols) {
  Array out({static_cast<py::ssize_t>(rows.size()), static_cast<py::ssize_t>(cols)});
  double* o = out.mutable_data();
  for (size_t i = 0; i < rows.size(); ++i) {
    for (int j = 0; j < cols; ++j) o[i * cols + j] = rows[i].empty() ? NAN : rows[i][j];
  }
  return out;
}

IntArray intArray(const std::vector<int>& values) {
  IntArray out(static_cast<py::ssize_t>(values.size()));
  std::copy(values.begin(), values.end(), out.mutable_data());
  return out;
}

Repr& Repr::key(const char* key) {
  out_ << (first_ ? "" : ", ") << key << "=";
  first_ = false;
  return *this;
}

Repr& Repr::field(const char* k, const std::string& text) {
  key(k).out_ << text;
  return *this;
}

Repr& Repr::text(const char* k, const std::string& value) {
  return field(k, py::repr(py::str(value)).cast<std::string>());
}

Repr& Repr::number(const char* k, double value) {
  key(k).out_ << value;
  return *this;
}

Repr& Repr::integer(const char* k, long long value) {
  key(k).out_ << value;
  return *this;
}

Repr& Repr::flag(const char* k, bool value) { return field(k, value ? "True" : "False"); }

Repr& Repr::array(const char* k, const py::array& value) {
  std::string shape = "array(";
  for (py::ssize_t i = 0; i < value.ndim(); ++i) shape += (i ? ", " : "") + std::to_string(value.shape(i));
  return field(k, shape + ")");
}

}  // namespace tetherplan::bindings
