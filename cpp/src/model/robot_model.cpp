#include "tetherplan/model/robot_model.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <functional>
#include <mutex>
#include <sstream>

#include <console_bridge/console.h>
#include <kdl/frames.hpp>
#include <kdl/segment.hpp>
#include <urdf_parser/urdf_parser.h>

namespace tetherplan {
namespace {

// urdfdom reports parse problems through console_bridge and returns null;
// capturing them lets the ModelError say what was wrong instead of "failed".
class CapturingLog : public console_bridge::OutputHandler {
 public:
  void log(const std::string& text, console_bridge::LogLevel level, const char*, int) override {
    if (level >= console_bridge::CONSOLE_BRIDGE_LOG_WARN) {
      if (!messages.empty()) messages += "; ";
      messages += text;
    }
  }
  std::string messages;
};

std::mutex& parseMutex() {
  static std::mutex m;
  return m;
}

KDL::Frame toKdl(const urdf::Pose& pose) {
  const urdf::Rotation& r = pose.rotation;
  return KDL::Frame(KDL::Rotation::Quaternion(r.x, r.y, r.z, r.w),
                    KDL::Vector(pose.position.x, pose.position.y, pose.position.z));
}

KDL::Joint toKdlJoint(const urdf::Joint& joint, const KDL::Frame& parent_to_joint,
                      const std::string& source) {
  const KDL::Vector axis_local(joint.axis.x, joint.axis.y, joint.axis.z);
  switch (joint.type) {
    case urdf::Joint::FIXED:
      return KDL::Joint(joint.name, KDL::Joint::Fixed);
    case urdf::Joint::REVOLUTE:
    case urdf::Joint::CONTINUOUS:
      return KDL::Joint(joint.name, parent_to_joint.p, parent_to_joint.M * axis_local,
                        KDL::Joint::RotAxis);
    case urdf::Joint::PRISMATIC:
      return KDL::Joint(joint.name, parent_to_joint.p, parent_to_joint.M * axis_local,
                        KDL::Joint::TransAxis);
    default:
      throw ModelError(source + ": joint '" + joint.name +
                       "' is floating or planar; only fixed, revolute, continuous and "
                       "prismatic joints are supported");
  }
}

Eigen::Isometry3d toEigenPose(const urdf::Pose& pose) {
  Eigen::Isometry3d out = Eigen::Isometry3d::Identity();
  const urdf::Rotation& r = pose.rotation;
  out.linear() = Eigen::Quaterniond(r.w, r.x, r.y, r.z).normalized().toRotationMatrix();
  out.translation() << pose.position.x, pose.position.y, pose.position.z;
  return out;
}

void collectCollisions(const urdf::Link& link, const std::string& source,
                       std::vector<CollisionElement>& out) {
  for (const urdf::CollisionSharedPtr& collision : link.collision_array) {
    if (!collision || !collision->geometry) continue;
    CollisionElement e;
    e.link = link.name;
    e.origin = toEigenPose(collision->origin);
    const urdf::Geometry& g = *collision->geometry;
    switch (g.type) {
      case urdf::Geometry::BOX: {
        const auto& box = static_cast<const urdf::Box&>(g);
        e.kind = CollisionElement::Kind::Box;
        e.dims << box.dim.x, box.dim.y, box.dim.z;
        break;
      }
      case urdf::Geometry::CYLINDER: {
        const auto& cyl = static_cast<const urdf::Cylinder&>(g);
        e.kind = CollisionElement::Kind::Cylinder;
        e.dims << cyl.radius, cyl.length, 0.0;
        break;
      }
      case urdf::Geometry::SPHERE: {
        e.kind = CollisionElement::Kind::Sphere;
        e.dims << static_cast<const urdf::Sphere&>(g).radius, 0.0, 0.0;
        break;
      }
      case urdf::Geometry::MESH: {
        const auto& mesh = static_cast<const urdf::Mesh&>(g);
        e.kind = CollisionElement::Kind::Mesh;
        e.mesh_filename = mesh.filename;
        e.mesh_scale << mesh.scale.x, mesh.scale.y, mesh.scale.z;
        break;
      }
      default:
        throw ModelError(source + ": link '" + link.name + "' has an unsupported collision geometry");
    }
    out.push_back(e);
  }
}

// The URDF parsed by urdfdom, its console messages kept for the error.
urdf::ModelInterfaceSharedPtr parseUrdf(const std::string& xml, const std::string& source) {
  urdf::ModelInterfaceSharedPtr urdf_model;
  std::lock_guard<std::mutex> lock(parseMutex());
  CapturingLog capture;
  console_bridge::useOutputHandler(&capture);
  try {
    urdf_model = urdf::parseURDF(xml);
  } catch (const std::exception& e) {
    capture.messages += e.what();
  }
  console_bridge::restorePreviousOutputHandler();
  if (!urdf_model) {
    throw ModelError(source + ": not a valid URDF" +
                     (capture.messages.empty() ? std::string() : " (" + capture.messages + ")"));
  }
  return urdf_model;
}

JointInfo jointInfo(const urdf::Joint& joint, const std::string& parent, const std::string& child,
                    const std::string& source) {
  JointInfo info;
  info.name = joint.name;
  info.parent_link = parent;
  info.child_link = child;
  info.movable = joint.type == urdf::Joint::REVOLUTE || joint.type == urdf::Joint::CONTINUOUS ||
                 joint.type == urdf::Joint::PRISMATIC;
  info.continuous = joint.type == urdf::Joint::CONTINUOUS;
  info.prismatic = joint.type == urdf::Joint::PRISMATIC;
  if (info.continuous) {
    info.lower = -M_PI;
    info.upper = M_PI;
  } else if (info.movable) {
    if (!joint.limits) throw ModelError(source + ": joint '" + joint.name + "' has no <limit>");
    info.lower = joint.limits->lower;
    info.upper = joint.limits->upper;
    if (!(info.lower <= info.upper)) {
      throw ModelError(source + ": joint '" + joint.name + "' has lower limit above its upper limit");
    }
  }
  return info;
}

}  // namespace

RobotModel RobotModel::fromUrdfFile(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw ModelError(path + ": cannot open the URDF file");
  std::stringstream buffer;
  buffer << in.rdbuf();
  return fromUrdfString(buffer.str(), path);
}

RobotModel RobotModel::fromUrdfString(const std::string& xml, const std::string& source) {
  RobotModel model;
  model.build(xml, source);
  return model;
}

void RobotModel::build(const std::string& xml, const std::string& source) {
  source_ = source;
  const urdf::ModelInterfaceSharedPtr urdf_model = parseUrdf(xml, source);
  name_ = urdf_model->getName();
  urdf::LinkConstSharedPtr root = urdf_model->getRoot();
  if (!root) throw ModelError(source + ": the URDF has no root link");
  root_link_ = root->name;
  tree_ = std::make_shared<KDL::Tree>(root_link_);

  link_names_.push_back(root_link_);
  link_index_[root_link_] = 0;
  parent_link_[root_link_] = "";
  collectCollisions(*root, source, collision_elements_);
  steps_.push_back(TreeStep{0, -1, -1, CompiledJoint{}});

  // Depth-first so that every parent is posed before its children.
  std::function<void(const urdf::LinkConstSharedPtr&)> visit =
      [&](const urdf::LinkConstSharedPtr& link) {
        for (const urdf::LinkSharedPtr& child : link->child_links) {
          const urdf::JointSharedPtr& joint = child->parent_joint;
          const KDL::Frame parent_to_joint = toKdl(joint->parent_to_joint_origin_transform);
          KDL::Segment segment(child->name, toKdlJoint(*joint, parent_to_joint, source),
                               parent_to_joint);
          if (!tree_->addSegment(segment, link->name)) {
            throw ModelError(source + ": cannot add link '" + child->name + "' to the tree");
          }
          const JointInfo info = jointInfo(*joint, link->name, child->name, source);
          joint_index_[info.name] = static_cast<int>(joints_.size());
          joints_.push_back(info);

          TreeStep step;
          step.link = static_cast<int>(link_names_.size());
          step.parent = link_index_.at(link->name);
          try {
            step.joint = compileSegment(segment);
          } catch (const std::invalid_argument& e) {
            throw ModelError(source + ": " + e.what());
          }
          if (info.movable) {
            step.joint_slot = static_cast<int>(movable_names_.size());
            movable_index_[info.name] = step.joint_slot;
            movable_names_.push_back(info.name);
          }
          link_index_[child->name] = step.link;
          parent_link_[child->name] = link->name;
          collectCollisions(*child, source, collision_elements_);
          link_names_.push_back(child->name);
          steps_.push_back(step);
          visit(child);
        }
      };
  visit(root);
  q_full_ = Eigen::VectorXd::Zero(static_cast<int>(movable_names_.size()));
}

bool RobotModel::hasLink(const std::string& link) const { return link_index_.count(link) > 0; }

int RobotModel::linkIndex(const std::string& link) const {
  auto it = link_index_.find(link);
  return it == link_index_.end() ? -1 : it->second;
}

const std::string& RobotModel::parentLink(const std::string& link) const {
  auto it = parent_link_.find(link);
  if (it == parent_link_.end()) {
    throw std::invalid_argument(source_ + ": no link named '" + link + "'");
  }
  return it->second;
}

const std::string& RobotModel::armTipLink(const std::string& arm_name) const {
  arm(arm_name);
  return arm_tip_links_[arm_index_.at(arm_name)];
}

const std::string& RobotModel::armBaseLink(const std::string& arm_name) const {
  arm(arm_name);
  return arm_base_links_[arm_index_.at(arm_name)];
}

int RobotModel::movableJointIndex(const std::string& joint) const {
  auto it = movable_index_.find(joint);
  return it == movable_index_.end() ? -1 : it->second;
}

const JointInfo& RobotModel::joint(const std::string& name) const {
  auto it = joint_index_.find(name);
  if (it == joint_index_.end()) {
    throw std::invalid_argument(source_ + ": no joint named '" + name + "'");
  }
  return joints_[it->second];
}

void RobotModel::setJointPosition(const std::string& joint_name, double value) {
  const int slot = movableJointIndex(joint_name);
  if (slot < 0) {
    throw std::invalid_argument(source_ + ": no movable joint named '" + joint_name + "'");
  }
  if (!std::isfinite(value)) {
    throw std::invalid_argument("value of joint '" + joint_name + "' is not finite");
  }
  const JointInfo& info = joint(joint_name);
  if (!info.continuous && (value < info.lower - 1e-12 || value > info.upper + 1e-12)) {
    throw std::invalid_argument("value " + std::to_string(value) + " of joint '" + joint_name +
                                "' is outside its limits [" + std::to_string(info.lower) + ", " +
                                std::to_string(info.upper) + "]");
  }
  q_full_[slot] = value;
  refreshArmBases();
}

void RobotModel::linkPoses(const Eigen::VectorXd& q_full,
                           std::vector<Eigen::Isometry3d>& out) const {
  if (q_full.size() != q_full_.size()) {
    throw std::invalid_argument("full configuration needs " + std::to_string(q_full_.size()) +
                                " values, got " + std::to_string(q_full.size()));
  }
  out.resize(link_names_.size());
  out[0] = Eigen::Isometry3d::Identity();
  for (size_t i = 1; i < steps_.size(); ++i) stepPose(steps_[i], q_full, out);
}

// A link's pose from its parent's through the chain's compiled joint step,
// the one formula both linkPoses and updateLinkPoses use, so that they
// agree to the last bit.
void RobotModel::stepPose(const TreeStep& step, const Eigen::VectorXd& q_full, std::vector<Eigen::Isometry3d>& out) {
  Eigen::Matrix3d rotation = out[step.parent].linear();
  Eigen::Vector3d position = out[step.parent].translation();
  step.joint.apply(step.joint_slot >= 0 ? q_full[step.joint_slot] : 0.0, rotation, position);
  Eigen::Isometry3d& pose = out[step.link];
  pose.linear() = rotation;
  pose.translation() = position;
  pose.makeAffine();
}

void RobotModel::updateLinkPoses(const Eigen::VectorXd& q_full, const Eigen::VectorXd& previous,
                                 std::vector<Eigen::Isometry3d>& out, std::vector<char>& moved) const {
  if (q_full.size() != q_full_.size() || previous.size() != q_full_.size() || out.size() != link_names_.size()) {
    throw std::invalid_argument("updateLinkPoses: configurations or poses of the wrong size");
  }
  moved.assign(link_names_.size(), 0);
  // Parents come before children, so a link's parent is settled first.
  for (size_t i = 1; i < steps_.size(); ++i) {
    const TreeStep& step = steps_[i];
    const int slot = step.joint_slot;
    if (!moved[step.parent] && (slot < 0 || q_full[slot] == previous[slot])) continue;
    moved[step.link] = 1;
    stepPose(step, q_full, out);
  }
}

Eigen::Isometry3d RobotModel::linkPose(const std::string& link) const {
  auto it = link_index_.find(link);
  if (it == link_index_.end()) {
    throw std::invalid_argument(source_ + ": no link named '" + link + "'");
  }
  std::vector<Eigen::Isometry3d> poses;
  linkPoses(q_full_, poses);
  return poses[it->second];
}

std::vector<double> RobotModel::reachBelow(int slot) const {
  if (slot < 0 || slot >= static_cast<int>(movable_names_.size())) {
    throw std::invalid_argument(source_ + ": reachBelow: no movable joint slot " + std::to_string(slot));
  }
  std::vector<double> reach(link_names_.size(), -1.0);
  for (size_t i = 1; i < steps_.size(); ++i) {
    const TreeStep& step = steps_[i];
    if (step.joint_slot == slot) {
      // The axis passes through the child frame's origin.
      reach[step.link] = 0.0;
    } else if (reach[step.parent] >= 0.0) {
      double travel = 0.0;
      if (step.joint.type == CompiledJoint::Type::Prismatic) {
        const JointInfo& info = joint(movable_names_[step.joint_slot]);
        travel = std::max(std::abs(info.lower), std::abs(info.upper));
      }
      reach[step.link] = reach[step.parent] + step.joint.origin.translation().norm() + travel;
    }
  }
  return reach;
}

void RobotModel::jointAxis(int slot, int& child_link, Eigen::Vector3d& axis_in_child) const {
  for (const TreeStep& step : steps_) {
    if (step.joint_slot != slot) continue;
    child_link = step.link;
    // A turn about the axis leaves the axis where it was.
    axis_in_child = step.joint.axis;
    return;
  }
  throw std::invalid_argument(source_ + ": jointAxis: no movable joint slot " + std::to_string(slot));
}

const ArmChain& RobotModel::addArm(const std::string& arm_name, const std::string& base_link,
                                   const std::string& tip_link) {
  if (hasArm(arm_name)) throw std::invalid_argument("arm '" + arm_name + "' already exists");
  for (const std::string* link : {&base_link, &tip_link}) {
    if (!hasLink(*link)) {
      throw std::invalid_argument(source_ + ": arm '" + arm_name + "' names link '" + *link +
                                  "', which the URDF does not have");
    }
  }
  // KDL would happily build a chain that climbs up the tree; an arm must go
  // from its base down to its tip.
  bool descends = false;
  for (std::string link = tip_link;;) {
    if (link == base_link) {
      descends = true;
      break;
    }
    auto seg = tree_->getSegment(link);
    if (link == root_link_) break;
    link = seg->second.parent->first;
  }
  if (!descends || base_link == tip_link) {
    throw std::invalid_argument(source_ + ": arm '" + arm_name + "': link '" + tip_link +
                                "' is not below link '" + base_link + "' in the tree");
  }
  KDL::Chain chain;
  if (!tree_->getChain(base_link, tip_link, chain)) {
    throw std::invalid_argument(source_ + ": no chain from '" + base_link + "' to '" + tip_link +
                                "'");
  }
  std::vector<std::string> names;
  std::vector<bool> continuous;
  std::vector<double> lo, hi;
  for (unsigned i = 0; i < chain.getNrOfSegments(); ++i) {
    const KDL::Joint& j = chain.getSegment(i).getJoint();
    if (j.getType() == KDL::Joint::Fixed) continue;
    const JointInfo& info = joint(j.getName());
    names.push_back(info.name);
    continuous.push_back(info.continuous);
    lo.push_back(info.lower);
    hi.push_back(info.upper);
  }
  if (names.empty()) {
    throw std::invalid_argument(source_ + ": arm '" + arm_name + "' has no movable joints between '" +
                                base_link + "' and '" + tip_link + "'");
  }
  Eigen::VectorXd lower = Eigen::Map<Eigen::VectorXd>(lo.data(), lo.size());
  Eigen::VectorXd upper = Eigen::Map<Eigen::VectorXd>(hi.data(), hi.size());
  arms_.emplace_back(arm_name, chain, names, lower, upper, continuous);
  arm_base_links_.push_back(base_link);
  arm_tip_links_.push_back(tip_link);
  arm_index_[arm_name] = static_cast<int>(arms_.size()) - 1;
  refreshArmBases();
  return arms_.back();
}

const ArmChain& RobotModel::arm(const std::string& arm_name) const {
  auto it = arm_index_.find(arm_name);
  if (it == arm_index_.end()) {
    std::string known;
    for (const ArmChain& a : arms_) known += (known.empty() ? "" : ", ") + a.name();
    throw std::invalid_argument("unknown arm '" + arm_name + "' (arms: " + known + ")");
  }
  return arms_[it->second];
}

ArmChain& RobotModel::mutableArm(const std::string& arm_name) {
  return const_cast<ArmChain&>(static_cast<const RobotModel*>(this)->arm(arm_name));
}

std::vector<std::string> RobotModel::armNames() const {
  std::vector<std::string> names;
  for (const ArmChain& a : arms_) names.push_back(a.name());
  return names;
}

int RobotModel::armOffset(const std::string& arm) const {
  int offset = 0;
  for (const ArmChain& a : arms_) {
    if (a.name() == arm) return offset;
    offset += a.dof();
  }
  throw std::invalid_argument("unknown arm '" + arm + "'");
}

void RobotModel::refreshArmBases() {
  if (arms_.empty()) return;
  std::vector<Eigen::Isometry3d> poses;
  linkPoses(q_full_, poses);
  for (size_t i = 0; i < arms_.size(); ++i) {
    arms_[i].setBasePose(poses[link_index_.at(arm_base_links_[i])]);
  }
}

}  // namespace tetherplan
