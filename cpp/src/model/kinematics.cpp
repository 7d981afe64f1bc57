#include "tetherplan/model/kinematics.hpp"

#include <cmath>
#include <stdexcept>

namespace tetherplan {

Eigen::Isometry3d toEigen(const KDL::Frame& frame) {
  Eigen::Isometry3d out = Eigen::Isometry3d::Identity();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) out.linear()(r, c) = frame.M(r, c);
    out.translation()(r) = frame.p(r);
  }
  return out;
}

Eigen::Isometry3d CompiledJoint::motion(double q) const {
  switch (type) {
    case Type::Revolute: {
      Eigen::Isometry3d out;
      out.linear() = origin.linear() * Eigen::AngleAxisd(q, axis).toRotationMatrix();
      out.translation() = origin.translation();
      out.makeAffine();
      return out;
    }
    case Type::Prismatic: {
      Eigen::Isometry3d out = origin;
      out.translation() += origin.linear() * (axis * q);
      return out;
    }
    case Type::Fixed:
    default:
      return origin;
  }
}

void CompiledJoint::detectPrincipalAxis() {
  // Only an axis whose other two components are zero to rounding takes the
  // fast path; a slightly tilted axis must keep its tilt.
  principal_axis = -1;
  for (int i = 0; i < 3; ++i) {
    const double others = std::abs(axis[(i + 1) % 3]) + std::abs(axis[(i + 2) % 3]);
    if (others < 1e-15) {
      principal_axis = i;
      principal_sign = axis[i] > 0.0 ? 1.0 : -1.0;
    }
  }
}

void CompiledJoint::apply(double q, Eigen::Matrix3d& rotation, Eigen::Vector3d& position) const {
  position += rotation * origin.translation();
  rotation = rotation * origin.linear();
  if (type == Type::Prismatic) {
    position += rotation * (axis * q);
  } else if (type == Type::Revolute) {
    if (principal_axis >= 0) {
      // R * Rot_i(q): column i stays, the other two turn into each other.
      const double angle = principal_sign * q;
      const double c = std::cos(angle), s = std::sin(angle);
      const int a = (principal_axis + 1) % 3, b = (principal_axis + 2) % 3;
      const Eigen::Vector3d col_a = rotation.col(a), col_b = rotation.col(b);
      rotation.col(a) = c * col_a + s * col_b;
      rotation.col(b) = c * col_b - s * col_a;
    } else {
      rotation = rotation * Eigen::AngleAxisd(q, axis).toRotationMatrix();
    }
  }
}

CompiledJoint compileSegment(const KDL::Segment& segment) {
  // KDL poses a segment as "rotate about (or slide along) the joint axis given
  // in the parent frame, through the joint origin, then apply the rest pose".
  // Re-expressing the axis in the rest-pose frame turns that into
  // origin * motion(q), which is what the flat chain multiplies.
  const KDL::Joint& joint = segment.getJoint();
  CompiledJoint out;
  const KDL::Frame rest = segment.pose(0.0);
  out.origin = toEigen(rest);
  if (joint.getType() == KDL::Joint::Fixed) {
    out.type = CompiledJoint::Type::Fixed;
    return out;
  }
  const KDL::Vector axis_parent = joint.JointAxis();
  Eigen::Vector3d axis(axis_parent.x(), axis_parent.y(), axis_parent.z());
  const double norm = axis.norm();
  if (!(norm > 1e-12)) {
    throw std::invalid_argument("joint '" + joint.getName() + "' has a zero-length axis");
  }
  axis = out.origin.linear().transpose() * (axis / norm);
  const bool rotational = joint.getType() == KDL::Joint::RotAxis ||
                          joint.getType() == KDL::Joint::RotX ||
                          joint.getType() == KDL::Joint::RotY ||
                          joint.getType() == KDL::Joint::RotZ;
  if (rotational) {
    const KDL::Vector pivot = joint.JointOrigin() - rest.p;
    if (pivot.Norm() > 1e-12) {
      throw std::invalid_argument("joint '" + joint.getName() +
                                  "' rotates about a point away from its frame origin");
    }
    out.type = CompiledJoint::Type::Revolute;
  } else {
    out.type = CompiledJoint::Type::Prismatic;
  }
  out.axis = axis;
  out.detectPrincipalAxis();
  return out;
}

ArmChain::ArmChain(std::string name, const KDL::Chain& chain,
                   std::vector<std::string> joint_names, Eigen::VectorXd lower,
                   Eigen::VectorXd upper, std::vector<bool> continuous)
    : name_(std::move(name)),
      kdl_chain_(chain),
      joint_names_(std::move(joint_names)),
      urdf_lower_(std::move(lower)),
      urdf_upper_(std::move(upper)),
      continuous_(std::move(continuous)) {
  Eigen::Isometry3d pending = Eigen::Isometry3d::Identity();
  for (unsigned i = 0; i < kdl_chain_.getNrOfSegments(); ++i) {
    CompiledJoint joint = compileSegment(kdl_chain_.getSegment(i));
    if (joint.type == CompiledJoint::Type::Fixed) {
      pending = pending * joint.origin;
      continue;
    }
    joint.origin = pending * joint.origin;
    pending = Eigen::Isometry3d::Identity();
    joints_.push_back(joint);
  }
  tip_offset_ = pending;
  const int n = dof();
  if (n > kMaxArmDof) {
    throw std::invalid_argument("arm '" + name_ + "' has " + std::to_string(n) +
                                " joints; at most " + std::to_string(kMaxArmDof) +
                                " are supported");
  }
  if (static_cast<int>(joint_names_.size()) != n || urdf_lower_.size() != n ||
      urdf_upper_.size() != n || static_cast<int>(continuous_.size()) != n) {
    throw std::invalid_argument("arm '" + name_ + "': joint metadata does not match the chain");
  }
  lower_ = urdf_lower_;
  upper_ = urdf_upper_;
  // A turn leaves the distance from a point on its axis unchanged; each step
  // below adds at most its length, a prismatic joint its travel.
  reach_ = tip_offset_.translation().norm();
  for (int j = 0; j < n; ++j) {
    if (j > 0) reach_ += joints_[j].origin.translation().norm();
    if (joints_[j].type == CompiledJoint::Type::Prismatic) {
      reach_ += std::max(std::abs(urdf_lower_[j]), std::abs(urdf_upper_[j]));
    }
  }
}

Eigen::Vector3d ArmChain::firstAxisPoint() const {
  return joints_.empty() ? base_.translation() : base_ * joints_[0].origin.translation();
}

bool ArmChain::mightReach(const Eigen::Vector3d& point, double tolerance) const {
  return (point - firstAxisPoint()).norm() <= reach_ + tolerance;
}

void ArmChain::setPlanningLimits(const Eigen::VectorXd& lower, const Eigen::VectorXd& upper) {
  if (lower.size() != dof() || upper.size() != dof()) {
    throw std::invalid_argument("planning limits of arm '" + name_ + "' need " +
                                std::to_string(dof()) + " values each");
  }
  for (int i = 0; i < dof(); ++i) {
    if (!std::isfinite(lower[i]) || !std::isfinite(upper[i]) || !(lower[i] <= upper[i])) {
      throw std::invalid_argument("planning limits of joint '" + joint_names_[i] +
                                  "' are not a finite interval lo <= hi");
    }
  }
  lower_ = lower;
  upper_ = upper;
}

Eigen::Isometry3d ArmChain::fk(const double* q) const {
  Eigen::Matrix3d rotation = base_.linear();
  Eigen::Vector3d position = base_.translation();
  for (int j = 0; j < dof(); ++j) joints_[j].apply(q[j], rotation, position);
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() = rotation;
  pose.translation() = position;
  return pose * tip_offset_;
}

void ArmChain::fkWithJacobian(const double* q, Eigen::Isometry3d& tip, ArmJacobian& jac) const {
  const int n = dof();
  jac.resize(6, n);
  Eigen::Matrix<double, 3, Eigen::Dynamic, 0, 3, kMaxArmDof> axes(3, n), points(3, n);
  Eigen::Matrix3d rotation = base_.linear();
  Eigen::Vector3d position = base_.translation();
  for (int j = 0; j < n; ++j) {
    const CompiledJoint& joint = joints_[j];
    const Eigen::Matrix3d at_joint = rotation * joint.origin.linear();
    axes.col(j) = at_joint * joint.axis;
    points.col(j) = position + rotation * joint.origin.translation();
    joint.apply(q[j], rotation, position);
  }
  tip = Eigen::Isometry3d::Identity();
  tip.linear() = rotation;
  tip.translation() = position;
  tip = tip * tip_offset_;
  const Eigen::Vector3d p_tip = tip.translation();
  for (int j = 0; j < n; ++j) {
    const Eigen::Vector3d z = axes.col(j);
    if (joints_[j].type == CompiledJoint::Type::Revolute) {
      jac.block<3, 1>(0, j) = z.cross(p_tip - points.col(j));
      jac.block<3, 1>(3, j) = z;
    } else {
      jac.block<3, 1>(0, j) = z;
      jac.block<3, 1>(3, j).setZero();
    }
  }
}

double ArmChain::manipulability(const double* q) const {
  Eigen::Isometry3d tip;
  ArmJacobian jac;
  fkWithJacobian(q, tip, jac);
  // Redundant and square arms use det(J J^T); an arm with fewer than six
  // joints has a singular J J^T everywhere, so its own space J^T J is used.
  double det = 0.0;
  if (dof() >= 6) {
    det = (jac * jac.transpose()).determinant();
  } else {
    det = (jac.transpose() * jac).determinant();
  }
  return std::sqrt(std::max(det, 0.0));
}

double ArmChain::jointLimitPenalty(const double* q) const {
  // Per-joint factor 1 - exp(-k (q-l)(u-q)/(u-l)^2): about 1 in the middle of
  // the range, 0 at either limit. k = 50 keeps the factor above 0.9 until a
  // joint is within 5% of its range from a limit.
  constexpr double k = 50.0;
  double penalty = 1.0;
  for (int j = 0; j < dof(); ++j) {
    if (continuous_[j]) continue;
    const double range = upper_[j] - lower_[j];
    if (!(range > 0.0)) return 0.0;
    const double slack = (q[j] - lower_[j]) * (upper_[j] - q[j]) / (range * range);
    if (slack <= 0.0) return 0.0;
    penalty *= 1.0 - std::exp(-k * slack);
  }
  return penalty;
}

double ArmChain::penalizedManipulability(const double* q) const {
  return manipulability(q) * jointLimitPenalty(q);
}

bool ArmChain::withinLimits(const double* q, double tolerance) const {
  for (int j = 0; j < dof(); ++j) {
    if (!(q[j] >= lower_[j] - tolerance && q[j] <= upper_[j] + tolerance)) return false;
  }
  return true;
}

Eigen::Matrix<double, 6, 1> poseError(const Eigen::Isometry3d& current,
                                      const Eigen::Isometry3d& target) {
  Eigen::Matrix<double, 6, 1> err;
  err.head<3>() = target.translation() - current.translation();
  Eigen::Quaterniond dq(target.linear() * current.linear().transpose());
  dq.normalize();
  if (dq.w() < 0.0) dq.coeffs() = -dq.coeffs();
  const Eigen::Vector3d v = dq.vec();
  const double s = v.norm();
  if (s < 1e-12) {
    err.tail<3>() = 2.0 * v;
  } else {
    err.tail<3>() = (2.0 * std::atan2(s, dq.w()) / s) * v;
  }
  return err;
}

}  // namespace tetherplan
