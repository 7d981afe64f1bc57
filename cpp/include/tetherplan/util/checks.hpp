// Argument checks written once for the core and its bindings. Each throws
// std::invalid_argument with a message that starts with the argument's name.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include <Eigen/Geometry>

namespace tetherplan {

// The orthonormality bound of a rigid transform's rotation (the Python
// checks use the same).
constexpr double kRigidTolerance = 1e-6;

// "<what> contains NaN or inf".
void requireFinite(const double* values, std::size_t count, const std::string& what);
// Row-major rows x cols values: "<what> row <i> contains NaN or inf".
void requireFiniteRows(const double* values, std::size_t rows, std::size_t cols, const std::string& what);
// "<what> needs <size> values, got <n>", then requireFinite.
void requireFiniteVector(const std::vector<double>& values, std::size_t size, const std::string& what);
// "<what> must be a positive finite number, got <value>".
void requirePositive(double value, const std::string& what);

// What keeps a row-major 4x4 matrix from being a rigid transform, if anything.
enum class RigidProblem { None, NotFinite, BottomRow, NotRotation };
RigidProblem rigidProblem(const double* matrix);

// A row-major 4x4 rigid transform; rejects what would silently poison a
// solve: NaN/inf entries, a bottom row other than 0 0 0 1, or a rotation
// that is not orthonormal with det +1.
Eigen::Isometry3d rigidFromRowMajor(const double* matrix, const std::string& what);

}  // namespace tetherplan
