// Joint-space motion planning for one arm: OMPL's RRT-Connect with a
// fixed-resolution motion check, our own seeded sampler (OMPL's generator is
// process-global, so it cannot make one query reproducible), shortcutting
// and discretisation.
#pragma once

#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "tetherplan/collision/scene.hpp"
#include "tetherplan/model/kinematics.hpp"
#include "tetherplan/util/status.hpp"

namespace tetherplan {

struct PlanRequest {
  std::string arm;
  std::vector<double> start;   // the arm's joints
  std::vector<double> goal;
  // Configuration of every arm (scene order); the planned arm's entries are
  // ignored. The other arms hold still here unless `other_path` is given.
  std::vector<double> all_arms;
  // Optional: states (each a full all-arms vector) that the other arms move
  // through meanwhile. A planned state must then be valid against every one
  // of them: conservative, so any timing of the two motions is safe.
  std::vector<std::vector<double>> other_path;
  // Optional: with `cable_length` > 0 every state also checks the cable
  // T -> T + cable_length υ -> cable_anchor, T and υ fixed in the planned
  // arm's TCP frame (the held tool's tail and its normal): the straight
  // stretch a slider would hold behind the tool, then up to a balancer.
  double cable_length = 0.0;
  Eigen::Vector3d cable_tail_in_tcp = Eigen::Vector3d::Zero();
  Eigen::Vector3d cable_normal_in_tcp = Eigen::Vector3d::UnitX();
  Eigen::Vector3d cable_anchor = Eigen::Vector3d::Zero();
  // Optional, with cable_length > 0: other stretches T -> T + offset (TCP
  // frame) the slider may hold the cable along instead. A state is then
  // valid when the robot is and the cable along any one of them is clear:
  // the room behind the tail may turn during the motion, as the slider's
  // placement does, where no one direction is clear at both ends.
  std::vector<Eigen::Vector3d> cable_alternatives_in_tcp;
  // With cable_length > 0: a stretch whose slider end T + offset lies below
  // this height is not clear (the slider keeps its clearance off the table).
  double cable_min_slider_z = -std::numeric_limits<double>::infinity();
  // With cable_reach_radius > 0: nor is one whose slider end lies farther
  // than that from cable_reach_center (where the cable arm can hold it).
  Eigen::Vector3d cable_reach_center = Eigen::Vector3d::Zero();
  double cable_reach_radius = 0.0;
  double resolution = 0.02;  // max joint step (rad) between checked states
  // RRT-Connect's budget is tree nodes (both trees), so that whether and
  // how a query succeeds does not depend on the machine's speed or load;
  // time_limit (s) is only a safety cap, set well above what the nodes take.
  int max_nodes = 8000;  // about 2 s of a hard query on a 2-core machine
  double time_limit = 10.0;
  std::uint64_t seed = 0;
  int shortcut_rounds = 100;
};

struct PlanResult {
  bool success = false;                 // status == PlanStatus::Ok
  PlanStatus status = PlanStatus::NoPath;
  std::string reason;                   // why not, for a person to act on
  std::vector<std::vector<double>> path;  // discretised, start and goal included
  int waypoints = 0;                    // before discretisation, after shortcutting
  bool direct = false;                  // the straight segment was valid: no RRT needed
  std::uint64_t validity_checks = 0;
  int nodes = 0;                        // RRT-Connect's tree nodes (0 for a direct motion)
  double seconds = 0.0;
};

PlanResult planArm(CollisionScene& scene, const PlanRequest& request);

// Number of equal steps so that no joint moves more than `resolution` in one.
int stepsBetween(const double* a, const double* b, int dof, double resolution);

}  // namespace tetherplan
