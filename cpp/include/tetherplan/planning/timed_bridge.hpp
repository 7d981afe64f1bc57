// A bridge for the cable-holding arm over a gap of the CMMS (SPEC §6.3)
// planned against the other arm's timed motion rather than against all of
// it at once: trees over (joints, state index), one from the start and one
// back in time from the goal, in which every step moves the arm by at most
// the resolution while the other arm either advances one state or waits.
// Each planned state is checked with the other arm at that state, the
// slider in the hand and the cable T -> S -> anchor through it,
// and the cable's bend at T is bounded, so the bridge keeps the cable
// behind the tool too.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "tetherplan/collision/scene.hpp"
#include "tetherplan/planning/held_cable.hpp"
#include "tetherplan/util/status.hpp"

namespace tetherplan {

struct TimedBridgeRequest : HeldCable {
  std::string arm;                              // the arm that moves (it holds the slider)
  std::vector<double> start, goal;              // its joints at gap state 0 and at the last gap state
  // Gap states 0..G, each a full all-arms vector (the moving arm's entries
  // are replaced), and the tool's pose at each.
  std::vector<std::vector<double>> others;
  std::vector<Eigen::Isometry3d> tool_poses;
  double resolution = 0.02;              // max joint step between states (rad)
  double time_limit = 1.0;               // s
  int max_nodes = 50000;
  int shortcut_rounds = 100;
  std::uint64_t seed = 0;
};

struct TimedBridgeResult {
  bool success = false;  // status == PlanStatus::Ok
  PlanStatus status = PlanStatus::NoPath;
  std::string reason;
  // States after the start up to (G, goal): the other arm's state index
  // (non-decreasing, steps of 0 = wait or 1) and the moving arm's joints.
  std::vector<int> index;
  std::vector<std::vector<double>> q;
  long validity_checks = 0;
  int nodes = 0;
};

TimedBridgeResult planTimedBridge(CollisionScene& scene, const TimedBridgeRequest& request);

}  // namespace tetherplan
