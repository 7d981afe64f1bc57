// Slider candidates of the CMMS (SPEC §6.1-6.2, paper Eq. 5): for every
// state of a tool-holding path, where the slider should hold the cable, and
// whether the cable-holding arm can put it there: one batch call over the
// whole path.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "tetherplan/cable/cable_shape.hpp"
#include "tetherplan/collision/scene.hpp"
#include "tetherplan/model/ik_solver.hpp"
#include "tetherplan/util/status.hpp"

namespace tetherplan {

// Where the slider may go at a state, relative to the tool: T + R_t in_tool,
// raised by `lift` (world z) and then to z_min. Eq. 5 itself is
// in_tool = alpha_s υ, lift 0; other placements tilt the cable away from υ,
// shorten or lengthen the straight stretch, or carry the cable higher over
// an obstacle.
struct SliderPlacement {
  Eigen::Vector3d in_tool = Eigen::Vector3d(-0.12, 0, 0);
  double lift = 0.0;
};

struct SliderCandidateRequest {
  std::string slider_arm;
  std::string slider_object;                   // scene object attached to the slider arm per grasp
  std::vector<std::string> touch_links;        // the slider arm's fingers, allowed to touch the slider
  // The slider frame in the hand's TCP frame: fixed while held, whichever
  // variant (turn about the cable) a state uses.
  Eigen::Isometry3d slider_in_tcp = Eigen::Isometry3d::Identity();
  std::vector<Eigen::Isometry3d> tool_poses;   // N, world
  std::vector<std::vector<double>> all_arms;   // N full configurations; the slider arm's entries are replaced
  Eigen::Vector3d tail = Eigen::Vector3d(-0.11, 0, 0);
  Eigen::Vector3d tail_normal = Eigen::Vector3d(-1, 0, 0);
  Eigen::Vector3d anchor = Eigen::Vector3d(0.45, 0, 1.80);
  // Tried in order at every state, except that the placement the previous
  // state used is tried right after the first (the motion stays smooth).
  // With a fold bound (max_fold < pi), a placement that turns the cable at
  // the slider (foldAtSlider) beyond it is tried turned about T towards the
  // anchor just enough to keep within it, never as it is: a state no
  // placement holds within the bound is discarded.
  std::vector<SliderPlacement> placements;
  double max_fold = 3.141592653589793;  // rad
  double z_min = 0.947;
  CableShapeOptions cable;
  std::vector<Eigen::Isometry3d> tcp_in_slider;  // the allowed grasp variants
  std::vector<double> seed;                      // slider arm configuration before the path
  IkOptions ik;
  // Attempts for the placements after the first: they are near the first
  // and seeded from the neighbour's solution, so random restarts seldom
  // find what the seeded descent missed, and they cost most where nothing
  // can be held.
  int relaxed_ik_attempts = 2;
  // Longest stride a variant's track looks ahead over states it cannot
  // hold (1: every state tried).
  int max_skip = 16;
  // Fixed end: robot links (indices into the model's links) that the slack
  // beyond S must hang clear of, and the radius it is kept at from them.
  // The slack hangs as a catenary of the length beyond S (touching down on
  // the floor), whatever shape `cable` records: a cable drawn straight to
  // F would pass where the hanging one does not, and the hanging one drops
  // onto what lies below the slider. None: no such check.
  std::vector<int> hang_clear_of;
  double hang_radius = 0.0;
};

struct SliderCandidates {
  std::vector<Eigen::Vector3d> positions;       // S at each state: the placement used (the first when discarded)
  std::vector<Eigen::Isometry3d> slider_poses;  // slider frame, its z axis along S -> anchor
  std::vector<int> grasp;                       // chosen variant, -1 when discarded
  std::vector<std::vector<double>> q;           // slider arm solution (empty when discarded)
  std::vector<int> placement;                   // index into placements, -1 when discarded
  std::vector<std::vector<Eigen::Vector3d>> cables;  // T -> S -> anchor through positions[i]
  std::vector<CandidateVerdict> verdict;        // kept, or how far the first placement got in any variant
  long ik_calls = 0;
  long collision_checks = 0;
};

// The slider position of Eq. 5 for one tool pose: T + R_t (alpha_s υ), lifted
// to z_min when it would be lower.
Eigen::Vector3d sliderPosition(const Eigen::Isometry3d& tool_pose, const Eigen::Vector3d& tail,
                               const Eigen::Vector3d& tail_normal, double alpha_s, double z_min);
Eigen::Vector3d sliderPosition(const Eigen::Isometry3d& tool_pose, const Eigen::Vector3d& tail,
                               const SliderPlacement& placement, double z_min);

// Candidates for a whole path. `tcp_in_slider` lists the variants the hand
// may use at any state: one slider grasp with the slider turned about the
// cable, since the hand does not regrasp. Each variant is followed along
// the path on its own (at every state the placements in turn until one is
// kept, IK seeded from that variant's previous solution, the first state's
// from `seed`); then each state takes the variant that makes the arm's
// whole motion shortest (the sum of its largest joint steps between kept
// states), so that the arm does not flip between branches of its
// solutions. The scene's cable options (radius, ignored names) are the
// caller's.
SliderCandidates sliderCandidates(CollisionScene& scene, const SliderCandidateRequest& request);

}  // namespace tetherplan
