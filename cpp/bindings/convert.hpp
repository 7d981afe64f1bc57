// What every binding file shares: numpy arrays in (shape and value checks,
// written once, on top of util/checks) and out, and __repr__ text.
#pragma once

#include <cstdint>
#include <sstream>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

namespace tetherplan::bindings {

namespace py = pybind11;

using Array = py::array_t<double, py::array::c_style | py::array::forcecast>;
using IntArray = py::array_t<int, py::array::c_style | py::array::forcecast>;
using BoolArray = py::array_t<bool>;

// --- in -------------------------------------------------------------------
// `shape` entries < 0 match any size (shown as N).
void requireShape(const Array& a, const std::vector<py::ssize_t>& shape, const std::string& what);
// (dof,) and finite; the pointer stays valid while `q` lives.
const double* jointVector(const Array& q, int dof, const std::string& what);
// (N, dof), every row finite ("<what> row i contains NaN or inf"); N must be
// `rows` when rows >= 0.
const double* jointRows(const Array& qs, int dof, const std::string& what, py::ssize_t rows = -1);
std::vector<double> jointCopy(const Array& q, int dof, const std::string& what);
std::vector<std::vector<double>> rowsCopy(const Array& qs, int dof, const std::string& what, py::ssize_t rows = -1);
Eigen::Vector3d vec3(const Array& a, const std::string& what);  // (3,), finite
Eigen::Vector3d shape3(const Array& a, const std::string& what);  // (3,); the core checks the values
Eigen::Isometry3d poseArg(const Array& a, const std::string& what);  // (4, 4), rigid
// (N, 4, 4), each rigid ("<what>[i] ..."); N must be `count` when count >= 0.
std::vector<Eigen::Isometry3d> poseStack(const Array& a, const std::string& what, py::ssize_t count = -1);

// --- out ------------------------------------------------------------------
Array vectorArray(const double* values, py::ssize_t n);
Array poseArray(const Eigen::Isometry3d& pose);                    // (4, 4)
Array poseStackArray(const std::vector<Eigen::Isometry3d>& poses);  // (N, 4, 4)
Array pointArray(const Eigen::Vector3d& point);                    // (3,)
Array pointsArray(const std::vector<Eigen::Vector3d>& points);     // (K, 3)
// (N, cols); a row that is empty becomes NaN (e.g. a discarded state's joints).
Array rowsArray(const std::vector<std::vector<double>>& rows, int cols);
IntArray intArray(const std::vector<int>& values);
void writeRowMajor(const Eigen::Isometry3d& pose, double* out);
void writePoints(const std::vector<Eigen::Vector3d>& points, double* out);

// --- repr -----------------------------------------------------------------
// "Name(a=1, b='x', path=array(12, 6))".
class Repr {
 public:
  explicit Repr(const char* name) { out_ << name << "("; }
  Repr& field(const char* key, const std::string& text);  // already formatted
  Repr& text(const char* key, const std::string& value);  // quoted
  Repr& number(const char* key, double value);
  Repr& integer(const char* key, long long value);
  Repr& flag(const char* key, bool value);
  Repr& array(const char* key, const py::array& value);   // its shape only
  std::string str() const { return out_.str() + ")"; }

 private:
  Repr& key(const char* key);
  std::ostringstream out_;
  bool first_ = true;
};

}  // namespace tetherplan::bindings
