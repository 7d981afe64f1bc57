// Cable angle accumulation A_cc (SPEC §4, docs/angle_accumulation.md): how far
// the straight cable from the tool's tail has wound around the holding hand
// (acc_ee) or around the tool itself (acc_tool) over a sequence of states.
#pragma once

#include <cstddef>
#include <stdexcept>
#include <vector>

#include <Eigen/Core>

namespace tetherplan {

// Where the cable leaves the tool and which side the hand is on, all in the
// tool frame Σt. Validated (and normalised) by every function that takes it.
struct TailGeometry {
  Eigen::Vector3d tail{-0.11, 0.0, 0.0};        // T
  Eigen::Vector3d tail_normal{-1.0, 0.0, 0.0};  // υ: the unbent cable direction
  // u: towards the holding hand, perpendicular to υ. No default: it depends
  // on the grasp, and a zero vector is rejected rather than guessed.
  Eigen::Vector3d side_axis = Eigen::Vector3d::Zero();
  double beta = 1.5707963267948966;             // grasp angle, in (0, π/2]
};

struct AccOptions {
  // Bisection levels per state interval: 12 shrinks a step to 1/4096, far
  // below any motion a planner emits, so a jump that survives is not
  // sparsity but a discontinuity or a true ambiguity.
  int max_depth = 12;
};

struct AccSummary {
  int subdivided_intervals = 0;  // intervals i-1 -> i that needed bisection
  int midpoints = 0;             // interpolated states evaluated in total
  std::vector<int> unresolved;   // i of every interval i-1 -> i left ambiguous
};

// Caller-owned output arrays, n entries each (so that the Python binding can
// write straight into numpy buffers).
struct AccOutputs {
  double* bending;        // b_i in [0, π]
  double* phi;            // φ_i in (−π, π]
  double* phi_unwrapped;  // Φ_i
  double* acc;            // acc_ee + acc_tool
  double* acc_ee;         // max(0, Φ_i − β)
  double* acc_tool;       // max(0, −Φ_i − π/2)
};

struct AccResult {
  std::vector<double> bending, phi, phi_unwrapped, acc, acc_ee, acc_tool;
  AccSummary summary;
};

// tool_poses: n row-major 4x4 rigid transforms (Σt in the world); anchors: n
// world points (x, y, z), the first cable anchor of each state. Throws
// std::invalid_argument naming the bad input ("tool_poses[3]: ...").
AccSummary angleAccumulation(const double* tool_poses, const double* anchors, std::size_t n,
                             const TailGeometry& geometry, const AccOutputs& out,
                             const AccOptions& options = {});
AccResult angleAccumulation(const double* tool_poses, const double* anchors, std::size_t n,
                            const TailGeometry& geometry, const AccOptions& options = {});

// Thrown by sideAxis when the hand point gives no side (a ValueError
// subclass in Python, so that a caller can offer another point by type).
class TailAxisError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

// u from a point of the hand expressed in Σt (the TCP origin for SPEC §4):
// its offset from T with the υ component removed, normalised. Throws when the
// point is within min_offset of the tail axis (TailAxisError), where it gives no side (or
// only one picked by numerical noise).
Eigen::Vector3d sideAxis(const Eigen::Vector3d& hand_point, const Eigen::Vector3d& tail,
                         const Eigen::Vector3d& tail_normal, double min_offset = 1e-9);

// β: the least bending at which the cable from T reaches one of the points
// (gripper surface samples in Σt, n row-major xyz), clamped to
// [kMinGraspAngle, π/2]. No points, or none on the cable's side of T, gives π/2.
double graspAngle(const double* points, std::size_t n, const Eigen::Vector3d& tail,
                  const Eigen::Vector3d& tail_normal);

// A gripper point on the unbent cable would make β = 0; β is kept positive
// (SPEC: β ∈ (0, π/2]) and this small, so such a grasp accumulates at once.
constexpr double kMinGraspAngle = 1e-6;

// Into (−π, π].
double wrapAngle(double x);

}  // namespace tetherplan
