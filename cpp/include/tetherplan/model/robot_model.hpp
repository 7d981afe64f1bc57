// A robot as a kinematic tree built from a URDF, with named arm chains.
#pragma once

#include <map>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <kdl/tree.hpp>

#include "tetherplan/model/kinematics.hpp"

namespace tetherplan {

// Thrown for URDF content that cannot be turned into a model; the message
// names the file and the offending element so that users can fix it.
class ModelError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// One <collision> element of a URDF link. Meshes are named, not loaded: the
// Python side reads them (trimesh) and hands vertices to the collision scene.
struct CollisionElement {
  enum class Kind { Box, Cylinder, Sphere, Mesh };
  std::string link;
  Kind kind = Kind::Box;
  Eigen::Vector3d dims = Eigen::Vector3d::Zero();  // box: sizes; cylinder: (radius, length, 0); sphere: (radius, 0, 0)
  Eigen::Isometry3d origin = Eigen::Isometry3d::Identity();  // in the link frame
  std::string mesh_filename;
  Eigen::Vector3d mesh_scale = Eigen::Vector3d::Ones();
};

struct JointInfo {
  std::string name;
  std::string parent_link;
  std::string child_link;
  bool movable = false;  // revolute, continuous or prismatic
  bool continuous = false;
  bool prismatic = false;
  double lower = 0.0;
  double upper = 0.0;
};

class RobotModel {
 public:
  // `source` names where the XML came from, for error messages only.
  static RobotModel fromUrdfFile(const std::string& path);
  static RobotModel fromUrdfString(const std::string& xml, const std::string& source);

  const std::string& name() const { return name_; }
  const std::string& rootLink() const { return root_link_; }
  const std::vector<std::string>& linkNames() const { return link_names_; }
  const std::vector<JointInfo>& joints() const { return joints_; }
  // Movable joints in tree (depth-first) order; the index is the joint's slot
  // in a full configuration vector.
  const std::vector<std::string>& movableJointNames() const { return movable_names_; }
  bool hasLink(const std::string& link) const;
  int movableJointIndex(const std::string& joint) const;  // -1 when unknown
  const JointInfo& joint(const std::string& name) const;
  const KDL::Tree& tree() const { return *tree_; }
  const std::vector<CollisionElement>& collisionElements() const { return collision_elements_; }
  int linkIndex(const std::string& link) const;  // -1 when unknown
  // The link's parent link, or "" for the root.
  const std::string& parentLink(const std::string& link) const;

  // Values of joints that are not planned (waist, head, fingers). Setting one
  // re-poses the bases of the arms that sit downstream of it.
  void setJointPosition(const std::string& joint, double value);
  const Eigen::VectorXd& jointPositions() const { return q_full_; }

  // Arms: a chain from base_link to tip_link. All movable joints on the chain
  // are the arm's planned joints, in order from base to tip.
  const ArmChain& addArm(const std::string& arm, const std::string& base_link,
                         const std::string& tip_link);
  const ArmChain& arm(const std::string& arm) const;
  const std::string& armTipLink(const std::string& arm) const;
  const std::string& armBaseLink(const std::string& arm) const;
  ArmChain& mutableArm(const std::string& arm);  // to shrink planning limits
  bool hasArm(const std::string& arm) const { return arm_index_.count(arm) > 0; }
  std::vector<std::string> armNames() const;
  // Where an arm's joints start in an all-arms vector (arms in armNames() order).
  int armOffset(const std::string& arm) const;

  // World pose (root-link frame) of every link for a full configuration
  // vector (size = movableJointNames().size()), in linkNames() order.
  void linkPoses(const Eigen::VectorXd& q_full, std::vector<Eigen::Isometry3d>& out) const;
  // linkPoses where `out` already holds the poses for `previous`: only the
  // links below a joint whose value differs are recomputed, and `moved`
  // (per link) says which.
  void updateLinkPoses(const Eigen::VectorXd& q_full, const Eigen::VectorXd& previous,
                       std::vector<Eigen::Isometry3d>& out, std::vector<char>& moved) const;
  // World pose of one link with the stored joint positions.
  Eigen::Isometry3d linkPose(const std::string& link) const;
  // Per link, for any configuration: a bound on the distance from the axis
  // of the joint at `slot` to the link's frame origin (the lengths of the
  // steps between them, and the full travel of prismatic joints on the
  // way), or -1 for links that the joint does not move. A turn of dq moves
  // a point at distance r from the axis by at most r |dq|.
  std::vector<double> reachBelow(int slot) const;
  // The link the joint at `slot` moves (its frame's origin lies on the
  // joint's axis) and the axis in that link's frame.
  void jointAxis(int slot, int& child_link, Eigen::Vector3d& axis_in_child) const;

 private:
  RobotModel() = default;
  void build(const std::string& xml, const std::string& source);
  void refreshArmBases();
  struct TreeStep;
  static void stepPose(const TreeStep& step, const Eigen::VectorXd& q_full, std::vector<Eigen::Isometry3d>& out);

  struct TreeStep {  // one link in a parent-before-child order
    int link = -1;
    int parent = -1;   // index into link_names_, -1 for the root
    int joint_slot = -1;  // index into q_full_, -1 for fixed joints
    CompiledJoint joint;
  };

  std::string name_;
  std::string source_;
  std::string root_link_;
  std::shared_ptr<KDL::Tree> tree_;
  std::vector<std::string> link_names_;
  std::map<std::string, int> link_index_;
  std::vector<JointInfo> joints_;
  std::map<std::string, int> joint_index_;
  std::vector<std::string> movable_names_;
  std::map<std::string, int> movable_index_;
  std::vector<TreeStep> steps_;
  Eigen::VectorXd q_full_;
  std::vector<ArmChain> arms_;
  std::vector<std::string> arm_base_links_;
  std::vector<std::string> arm_tip_links_;
  std::vector<CollisionElement> collision_elements_;
  std::map<std::string, std::string> parent_link_;
  std::map<std::string, int> arm_index_;
};

}  // namespace tetherplan
