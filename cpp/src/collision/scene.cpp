// The scene's geometry and posing: bodies added, attached and moved, the
// static tree built, link and cable bodies posed per query (the queries
// themselves are in scene_queries.cpp, the pair lists in scene_pairs.cpp).
#include "tetherplan/collision/scene.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <stdexcept>

#include <fcl/geometry/shape/capsule.h>

#include "narrow_phase.hpp"
#include "scene_body.hpp"
#include "static_tree.hpp"
#include "tetherplan/util/checks.hpp"

namespace tetherplan {

namespace {

// Static bodies moved after the tree was built are checked one by one until
// this many have been, then the tree is rebuilt.
constexpr size_t kMaxLoose = 64;

}  // namespace

CollisionScene::CollisionScene(const RobotModel& model) : model_(model), tree_(std::make_unique<StaticTree>()) {
  arm_names_ = model_.armNames();
  if (arm_names_.empty()) throw std::invalid_argument("the robot model has no arms");
  for (const std::string& arm : arm_names_) {
    std::vector<int> slots;
    for (const std::string& joint : model_.arm(arm).jointNames()) {
      slots.push_back(model_.movableJointIndex(joint));
    }
    total_dof_ += static_cast<int>(slots.size());
    arm_slots_.push_back(slots);
    arm_tip_link_.push_back(model_.linkIndex(model_.armTipLink(arm)));
  }
  if (arm_names_.size() > 32) throw std::invalid_argument("the collision scene handles at most 32 arms");
  // Per link, the arms whose joints lie between it and the root.
  std::map<std::string, const JointInfo*> joint_above;
  for (const JointInfo& j : model_.joints()) joint_above[j.child_link] = &j;
  link_arms_.assign(model_.linkNames().size(), 0);
  for (size_t l = 0; l < model_.linkNames().size(); ++l) {
    for (std::string link = model_.linkNames()[l]; joint_above.count(link); link = joint_above[link]->parent_link) {
      for (size_t a = 0; a < arm_names_.size(); ++a) {
        const auto& names = model_.arm(arm_names_[a]).jointNames();
        if (std::find(names.begin(), names.end(), joint_above[link]->name) != names.end()) link_arms_[l] |= 1u << a;
      }
    }
  }
  q_full_ = model_.jointPositions();
  threads_ = defaultThreads();
}

CollisionScene::~CollisionScene() = default;

int CollisionScene::armIndexOf(const std::string& arm) const {
  for (size_t i = 0; i < arm_names_.size(); ++i) {
    if (arm_names_[i] == arm) return static_cast<int>(i);
  }
  throw std::invalid_argument("unknown arm '" + arm + "'");
}

void CollisionScene::addLinkShape(const std::string& link, const Shape& shape,
                                  const Eigen::Isometry3d& offset) {
  const int index = model_.linkIndex(link);
  if (index < 0) throw std::invalid_argument("no link named '" + link + "' in the robot model");
  std::lock_guard<std::mutex> lock(mutex_);
  auto body = std::make_unique<Body>();
  body->kind = Body::Kind::Link;
  body->owner = link;
  body->link = index;
  body->offset = offset;
  body->geometry = makeGeometry(shape, body->bound_center, body->bound_radius);
  body->volumes = shapeVolumes(shape);
  bodies_.push_back(std::move(body));
  pairs_dirty_ = true;
  ++geometry_version_;
  tree_dirty_ = true;
}

bool CollisionScene::hasObject(const std::string& name) const {
  for (const auto& body : bodies_) {
    if (body->kind == Body::Kind::Object && body->owner == name) return true;
  }
  return false;
}

namespace {

// The owners of the bodies of one kind, each once, in the order first seen.
template <typename Bodies, typename Kind>
std::vector<std::string> ownersOf(const Bodies& bodies, Kind kind) {
  std::vector<std::string> names;
  for (const auto& body : bodies) {
    if (body->kind == kind && std::find(names.begin(), names.end(), body->owner) == names.end()) {
      names.push_back(body->owner);
    }
  }
  return names;
}

}  // namespace

std::vector<std::string> CollisionScene::objectNames() const { return ownersOf(bodies_, Body::Kind::Object); }

std::vector<std::string> CollisionScene::linkNamesWithGeometry() const {
  return ownersOf(bodies_, Body::Kind::Link);
}

void CollisionScene::addObject(const std::string& name, const std::vector<Shape>& shapes,
                               const std::vector<Eigen::Isometry3d>& offsets,
                               const Eigen::Isometry3d& pose) {
  if (name.empty() || name == "cable") throw std::invalid_argument("object name '" + name + "' is reserved");
  if (model_.hasLink(name)) throw std::invalid_argument("object name '" + name + "' is a robot link");
  if (shapes.empty() || shapes.size() != offsets.size()) {
    throw std::invalid_argument("object '" + name + "' needs one offset per shape and at least one shape");
  }
  std::vector<std::unique_ptr<Body>> made;
  for (size_t i = 0; i < shapes.size(); ++i) {
    auto body = std::make_unique<Body>();
    body->kind = Body::Kind::Object;
    body->owner = name;
    body->offset = offsets[i];
    body->frame = pose;
    body->geometry = makeGeometry(shapes[i], body->bound_center, body->bound_radius);
    body->volumes = shapeVolumes(shapes[i]);
    made.push_back(std::move(body));
  }
  std::lock_guard<std::mutex> lock(mutex_);
  if (hasObject(name)) throw std::invalid_argument("an object named '" + name + "' already exists");
  for (auto& body : made) bodies_.push_back(std::move(body));
  pairs_dirty_ = true;
  ++geometry_version_;
  tree_dirty_ = true;
}

void CollisionScene::setObjectPose(const std::string& name, const Eigen::Isometry3d& pose) {
  std::lock_guard<std::mutex> lock(mutex_);
  bool found = false;
  for (auto& body : bodies_) {
    if (body->kind != Body::Kind::Object || body->owner != name) continue;
    if (body->attached_arm >= 0) {
      throw std::invalid_argument("object '" + name + "' is attached; detach it to place it");
    }
    body->frame = pose;
    found = true;
  }
  if (!found) throw std::invalid_argument("no object named '" + name + "'");
  ++geometry_version_;
  if (tree_dirty_) return;
  // Keep the tree: the moved bodies leave it and are checked one by one.
  for (size_t i = 0; i < bodies_.size(); ++i) {
    Body& body = *bodies_[i];
    if (body.kind != Body::Kind::Object || body.owner != name) continue;
    body.world = body.frame * body.offset;
    body.world_posed = true;
    body.world_center = body.world * body.bound_center;
    body.world_volumes = body.volumes.posed(body.world);
    body.volumes_posed = true;
    spheres_[i] = sphereOf(body);
    if (in_tree_[i]) {
      in_tree_[i] = 0;
      loose_.push_back(static_cast<int>(i));
    }
  }
  if (loose_.size() > kMaxLoose) tree_dirty_ = true;
}

void CollisionScene::attachObject(const std::string& name, const std::string& arm,
                                  const Eigen::Isometry3d& object_in_tcp,
                                  const std::vector<std::string>& touch_links) {
  const int arm_index = armIndexOf(arm);
  for (const std::string& link : touch_links) {
    if (!model_.hasLink(link)) throw std::invalid_argument("touch link '" + link + "' is not a robot link");
  }
  std::lock_guard<std::mutex> lock(mutex_);
  bool found = false;
  for (auto& body : bodies_) {
    if (body->kind != Body::Kind::Object || body->owner != name) continue;
    body->attached_arm = arm_index;
    body->frame = object_in_tcp;
    body->touch = std::set<std::string>(touch_links.begin(), touch_links.end());
    found = true;
  }
  if (!found) throw std::invalid_argument("no object named '" + name + "'");
  pairs_dirty_ = true;
  ++geometry_version_;
  tree_dirty_ = true;
}

void CollisionScene::detachObject(const std::string& name, const double* arm_q) {
  std::lock_guard<std::mutex> lock(mutex_);
  poseBodies(arm_q);
  bool found = false;
  for (auto& body : bodies_) {
    if (body->kind != Body::Kind::Object || body->owner != name) continue;
    if (body->attached_arm >= 0) {
      body->frame = link_poses_[arm_tip_link_[body->attached_arm]] * body->frame;
    }
    body->attached_arm = -1;
    body->touch.clear();
    found = true;
  }
  if (!found) throw std::invalid_argument("no object named '" + name + "'");
  pairs_dirty_ = true;
  ++geometry_version_;
  tree_dirty_ = true;
}

void CollisionScene::removeObject(const std::string& name) {
  std::lock_guard<std::mutex> lock(mutex_);
  const size_t before = bodies_.size();
  bodies_.erase(std::remove_if(bodies_.begin(), bodies_.end(),
                               [&](const std::unique_ptr<Body>& b) {
                                 return b->kind == Body::Kind::Object && b->owner == name;
                               }),
                bodies_.end());
  if (bodies_.size() == before) throw std::invalid_argument("no object named '" + name + "'");
  pairs_dirty_ = true;
  ++geometry_version_;
  tree_dirty_ = true;
}

void CollisionScene::setCableOptions(double radius, double tail_trim,
                                     const std::vector<std::string>& ignore, double robot_margin) {
  requirePositive(radius, "cable radius");
  if (!(tail_trim >= 0.0) || !std::isfinite(tail_trim)) {
    throw std::invalid_argument("cable tail trim must be >= 0");
  }
  if (!(robot_margin >= 0.0) || !std::isfinite(robot_margin)) {
    throw std::invalid_argument("cable robot margin must be >= 0");
  }
  std::lock_guard<std::mutex> lock(mutex_);
  cable_radius_ = radius;
  cable_tail_trim_ = tail_trim;
  cable_robot_margin_ = robot_margin;
  cable_ignore_ = std::set<std::string>(ignore.begin(), ignore.end());
  pairs_dirty_ = true;
  ++geometry_version_;
}

CollisionScene::Sphere CollisionScene::sphereOf(const Body& body) {
  return Sphere{body.world_center.x(), body.world_center.y(), body.world_center.z(), body.bound_radius};
}

int CollisionScene::carrierLink(const Body& body) const {
  const bool attached = body.kind == Body::Kind::Object && body.attached_arm >= 0;
  return attached ? arm_tip_link_[body.attached_arm] : body.link;
}

Eigen::Isometry3d CollisionScene::inCarrier(const Body& body) {
  const bool attached = body.kind == Body::Kind::Object && body.attached_arm >= 0;
  return attached ? body.frame * body.offset : body.offset;
}

const Eigen::Isometry3d& CollisionScene::worldOf(const Body& body) const {
  if (!body.world_posed) {
    body.world = link_poses_[carrierLink(body)] * inCarrier(body);
    body.world_posed = true;
  }
  return body.world;
}

const Volumes& CollisionScene::posedVolumes(const Body& body) {
  if (!body.volumes_posed) {
    body.volumes.poseInto(worldOf(body), body.world_volumes);
    body.volumes_posed = true;
  }
  return body.world_volumes;
}

void CollisionScene::rebuildTree() {
  if (pairs_dirty_) rebuildPairs();
  in_tree_.assign(bodies_.size(), 0);
  spheres_.resize(bodies_.size());
  loose_.clear();
  std::vector<Eigen::Vector3d> centers;
  std::vector<double> radii;
  std::vector<int> ids;
  for (int i : static_) {
    Body& body = *bodies_[i];
    body.world = body.frame * body.offset;
    body.world_posed = true;
    body.world_center = body.world * body.bound_center;
    body.world_volumes = body.volumes.posed(body.world);
    body.volumes_posed = true;
    spheres_[i] = sphereOf(body);
    if (body.world_center.allFinite() && std::isfinite(body.bound_radius)) {
      centers.push_back(body.world_center);
      radii.push_back(body.bound_radius);
      ids.push_back(i);
      in_tree_[i] = 1;
    } else {
      loose_.push_back(i);  // no finite bound: always checked
    }
  }
  tree_->build(centers, radii, ids);
  tree_dirty_ = false;
}

void CollisionScene::poseBodies(const double* arm_q) {
  for (int j = 0; j < total_dof_; ++j) {
    if (!std::isfinite(arm_q[j])) throw std::invalid_argument("arm configuration contains NaN or inf");
  }
  int offset = 0;
  for (size_t a = 0; a < arm_slots_.size(); ++a) {
    for (size_t j = 0; j < arm_slots_[a].size(); ++j) q_full_[arm_slots_[a][j]] = arm_q[offset + j];
    offset += static_cast<int>(arm_slots_[a].size());
  }
  if (pairs_dirty_) rebuildPairs();
  if (tree_dirty_) rebuildTree();  // static bodies are posed there and in setObjectPose
  // Only the links below a joint that moved since the last query, and the
  // bodies on them: a planner moving one arm leaves the rest in place.
  if (poses_known_) {
    model_.updateLinkPoses(q_full_, posed_q_, link_poses_, link_moved_);
  } else {
    model_.linkPoses(q_full_, link_poses_);
    link_moved_.assign(link_poses_.size(), 1);
    poses_known_ = true;
  }
  posed_q_ = q_full_;
  for (int index : moving_) {
    Body* body = bodies_[index].get();
    const int link = carrierLink(*body);
    if (link < 0 || !link_moved_[link]) continue;
    // The centre alone (a vector, not a whole pose): worldOf poses the rest when needed.
    const bool attached = body->kind == Body::Kind::Object && body->attached_arm >= 0;
    const Eigen::Vector3d center = body->offset * body->bound_center;
    body->world_center = link_poses_[link] * (attached ? body->frame * center : center);
    body->world_posed = false;
    body->volumes_posed = false;
    spheres_[index] = sphereOf(*body);
  }
}

std::unique_ptr<CollisionScene::Body> CollisionScene::cableBody(double radius) {
  auto body = std::make_unique<Body>();
  body->kind = Body::Kind::Cable;
  body->owner = "cable";
  body->owner_id = 0;
  body->geometry = std::make_shared<fcl::Capsuled>(radius, 0.0);
  return body;
}

void CollisionScene::poseSegment(Body& body, const Eigen::Vector3d& a, const Eigen::Vector3d& b, double length,
                                 double radius) {
  auto* capsule = static_cast<fcl::Capsuled*>(body.geometry.get());
  capsule->radius = radius;
  capsule->lz = length;
  capsule->computeLocalAABB();
  body.world = segmentPose(a, b);
  body.world_posed = true;
  body.bound_radius = radius + 0.5 * length;
  body.world_center = body.world.translation();
  Volumes& v = body.world_volumes;
  v.outer_count = v.inner_count = 1;
  v.outer[0] = v.inner[0] = Volume::capsule(a, b, radius);
  v.exact = true;
  body.volumes_posed = true;
}

void CollisionScene::poseCable(const CablePolyline& cable) {
  active_cable_segments_ = 0;
  if (cable.count == 0) return;
  if (cable.count < 2) throw std::invalid_argument("a cable needs at least 2 points");
  const int segments = cable.count - 1;
  while (static_cast<int>(cable_bodies_.size()) < segments) {
    cable_bodies_.push_back(cableBody(cable_radius_));
    cable_halo_bodies_.push_back(cableBody(cable_radius_ + cable_robot_margin_));
  }
  for (int s = 0; s < segments; ++s) {
    Eigen::Vector3d a(cable.points + 3 * s), b(cable.points + 3 * (s + 1));
    if (!a.allFinite() || !b.allFinite()) throw std::invalid_argument("cable point is not finite");
    Eigen::Vector3d dir = b - a;
    double length = dir.norm();
    if (length < 1e-12) continue;
    dir /= length;
    if (s == 0) {
      // The cable leaves the tool at T: its first stretch touches the tool
      // (and the fingers near it) by construction.
      if (length <= cable_tail_trim_) continue;
      a += dir * cable_tail_trim_;
      length -= cable_tail_trim_;
    }
    const int k = active_cable_segments_++;
    poseSegment(*cable_bodies_[k], a, b, length, cable_radius_);
    if (cable_robot_margin_ > 0.0) {
      poseSegment(*cable_halo_bodies_[k], a, b, length, cable_radius_ + cable_robot_margin_);
    }
  }
}

}  // namespace tetherplan
