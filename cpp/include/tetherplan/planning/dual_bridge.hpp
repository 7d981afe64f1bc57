// A repair for a stretch of the CMMS no timed bridge crosses (SPEC §6.3):
// both arms planned together, the tool arm leaving its OMMS path between
// two states of it. A timed bridge can only move the cable arm against the
// tool arm's fixed motion; where that motion sweeps the hand or the arm
// through every place the slider could be (the tool turning the tail
// through the other arm, say), no slider motion exists until the tool
// moves differently. RRT-Connect over both arms' joints at once: every
// state has the tool in its hand, the slider in the other, the cable
// T -> S -> anchor clear and its bend at T bounded.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "tetherplan/collision/scene.hpp"
#include "tetherplan/planning/held_cable.hpp"
#include "tetherplan/util/status.hpp"

namespace tetherplan {

struct DualBridgeRequest : HeldCable {
  std::string tool_arm, cable_arm;
  // The tool arm's joints, then the cable arm's, at the start and the goal.
  std::vector<double> start, goal;
  std::vector<double> all_arms;  // every arm's joints (the two moving arms' entries are replaced)
  Eigen::Isometry3d tool_in_tcp = Eigen::Isometry3d::Identity();
  double resolution = 0.02;              // max joint step of either arm between states (rad)
  double time_limit = 1.0;               // s
  int max_nodes = 20000;
  int shortcut_rounds = 100;
  std::uint64_t seed = 0;
};

struct DualBridgeResult {
  bool success = false;  // status == PlanStatus::Ok
  PlanStatus status = PlanStatus::NoPath;
  std::string reason;
  // States after the start up to the goal, each the tool arm's joints then
  // the cable arm's, no joint moving more than the resolution between two.
  std::vector<std::vector<double>> q;
  long validity_checks = 0;
  int nodes = 0;
};

DualBridgeResult planDualBridge(CollisionScene& scene, const DualBridgeRequest& request);

}  // namespace tetherplan
