// Forward kinematics, Jacobians and manipulability of one serial arm chain.
//
// The chain is extracted from the KDL tree once and compiled into a flat list
// of (fixed origin, joint axis) pairs so that the hot loops (IK iterations,
// collision posing, grid sweeps) run without KDL's virtual calls or heap
// allocation. KDL's own solvers stay available as the reference the tests
// compare against.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <kdl/chain.hpp>

namespace tetherplan {

// Arms with more joints than this are rejected at load time; it lets the
// per-solve matrices live on the stack.
constexpr int kMaxArmDof = 12;

using ArmVector = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxArmDof, 1>;
using ArmJacobian = Eigen::Matrix<double, 6, Eigen::Dynamic, 0, 6, kMaxArmDof>;

// A joint as "parent frame -> fixed origin -> motion about/along axis".
struct CompiledJoint {
  enum class Type { Fixed, Revolute, Prismatic };
  Type type = Type::Fixed;
  Eigen::Isometry3d origin = Eigen::Isometry3d::Identity();
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();  // unit, in the joint frame
  // When the axis is +-x, +-y or +-z: its index and sign. A rotation about a
  // coordinate axis only mixes two columns, which the chain's hot loop uses.
  int principal_axis = -1;
  double principal_sign = 1.0;

  Eigen::Isometry3d motion(double q) const;          // origin * joint motion
  void detectPrincipalAxis();
  // (R, p) <- (R, p) * origin * motion(q), without forming 4x4 products.
  void apply(double q, Eigen::Matrix3d& rotation, Eigen::Vector3d& position) const;
};

class ArmChain {
 public:
  ArmChain(std::string name, const KDL::Chain& chain, std::vector<std::string> joint_names,
           Eigen::VectorXd lower, Eigen::VectorXd upper, std::vector<bool> continuous);

  const std::string& name() const { return name_; }
  int dof() const { return static_cast<int>(joints_.size()); }
  const std::vector<std::string>& jointNames() const { return joint_names_; }
  const KDL::Chain& kdlChain() const { return kdl_chain_; }
  const std::vector<bool>& continuous() const { return continuous_; }

  // URDF limits; the planning limits start equal to them and may be shrunk.
  const Eigen::VectorXd& urdfLower() const { return urdf_lower_; }
  const Eigen::VectorXd& urdfUpper() const { return urdf_upper_; }
  const ArmVector& lower() const { return lower_; }
  const ArmVector& upper() const { return upper_; }
  void setPlanningLimits(const Eigen::VectorXd& lower, const Eigen::VectorXd& upper);

  // World pose of the chain's base link (set by the owning RobotModel).
  const Eigen::Isometry3d& basePose() const { return base_; }
  void setBasePose(const Eigen::Isometry3d& base) { base_ = base; }

  Eigen::Isometry3d fk(const double* q) const;
  // Tip pose and the geometric Jacobian in the world frame: rows 0-2 linear
  // velocity of the tip origin, rows 3-5 angular velocity.
  void fkWithJacobian(const double* q, Eigen::Isometry3d& tip, ArmJacobian& jac) const;

  // Yoshikawa's measure sqrt(det(J J^T)).
  double manipulability(const double* q) const;
  // Yoshikawa's measure times a joint-limit penalty, see joint_limit_penalty.
  double penalizedManipulability(const double* q) const;
  double jointLimitPenalty(const double* q) const;

  bool withinLimits(const double* q, double tolerance = 0.0) const;

  // Whether the tip can come within `tolerance` of `point` (world) at all.
  // No configuration takes it farther from the first joint's axis point
  // than the chain's lengths (and prismatic travel) add up to: beyond that
  // IK cannot succeed, and need not try.
  bool mightReach(const Eigen::Vector3d& point, double tolerance) const;
  double reach() const { return reach_; }
  // Where the first joint's axis passes through its frame's origin, in the world.
  Eigen::Vector3d firstAxisPoint() const;

 private:
  std::string name_;
  KDL::Chain kdl_chain_;
  std::vector<std::string> joint_names_;
  std::vector<CompiledJoint> joints_;  // fixed segments folded into origins
  Eigen::Isometry3d tip_offset_ = Eigen::Isometry3d::Identity();
  double reach_ = 0.0;  // the tip's farthest from firstAxisPoint()
  Eigen::Isometry3d base_ = Eigen::Isometry3d::Identity();
  Eigen::VectorXd urdf_lower_, urdf_upper_;
  ArmVector lower_, upper_;
  std::vector<bool> continuous_;
};

// Converts one KDL segment's joint into the compiled form.
CompiledJoint compileSegment(const KDL::Segment& segment);
Eigen::Isometry3d toEigen(const KDL::Frame& frame);

// Pose error (target relative to current) as a 6-vector in the world frame:
// position difference, then the rotation vector of R_target * R_current^T.
Eigen::Matrix<double, 6, 1> poseError(const Eigen::Isometry3d& current,
                                      const Eigen::Isometry3d& target);

}  // namespace tetherplan
