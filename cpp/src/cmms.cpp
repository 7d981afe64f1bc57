#include "tetherplan/cmms.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <stdexcept>

#include "tetherplan/rng.hpp"

namespace tetherplan {

Eigen::Vector3d sliderPosition(const Eigen::Isometry3d& tool_pose, const Eigen::Vector3d& tail,
                               const Eigen::Vector3d& tail_normal, double alpha_s, double z_min) {
  Eigen::Vector3d p = tool_pose * tail + tool_pose.linear() * (alpha_s * tail_normal.normalized());
  p.z() = std::max(p.z(), z_min);  // h_i: never below the slider clearance over the table
  return p;
}

namespace {

// Slider frame at p with its z axis (the cable hole) towards `towards`.
Eigen::Isometry3d sliderPose(const Eigen::Vector3d& p, const Eigen::Vector3d& towards) {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  Eigen::Vector3d dir = towards - p;
  if (dir.norm() > 1e-9) {
    pose.linear() = Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), dir.normalized()).toRotationMatrix();
  }
  pose.translation() = p;
  return pose;
}

struct PlacementTry {
  CandidateVerdict verdict = CandidateVerdict::NoIk;
  int grasp = -1;
  Eigen::VectorXd q;
};

// One placement at one state: every grasp variant solved from the previous
// solution, tried nearest first; the first collision-free one (arm, then
// cable) wins.
PlacementTry tryPlacement(CollisionScene& scene, const ArmChain& arm, const SliderCandidateRequest& request,
                          const Eigen::Isometry3d& slider, const std::vector<Eigen::Vector3d>& cable,
                          std::vector<double> all, int offset, const std::vector<double>& previous,
                          uint64_t stream, const IkOptions& ik, SliderCandidates& out) {
  const int dof = arm.dof();
  const size_t grasps = request.tcp_in_slider.size();
  std::vector<double> distance(grasps, INFINITY);
  std::vector<Eigen::VectorXd> solutions(grasps);
  for (size_t g = 0; g < grasps; ++g) {
    const IkResult r = solveIk(arm, slider * request.tcp_in_slider[g], previous.data(), Rng::derive(stream, g), ik);
    ++out.ik_calls;
    if (r.success) {
      solutions[g] = r.q;
      distance[g] = (r.q - Eigen::Map<const Eigen::VectorXd>(previous.data(), dof)).norm();
    }
  }
  std::vector<size_t> order(grasps);
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) { return distance[a] < distance[b]; });
  const std::vector<double> flat = flattenPoints(cable);
  PlacementTry best;
  for (size_t g : order) {
    if (!std::isfinite(distance[g])) break;
    std::copy(solutions[g].data(), solutions[g].data() + dof, all.begin() + offset);
    ++out.collision_checks;
    if (!scene.isValid(all.data(), CablePolyline{})) {
      if (best.verdict == CandidateVerdict::NoIk) best.verdict = CandidateVerdict::ArmCollision;
      continue;
    }
    ++out.collision_checks;
    if (!scene.isValid(all.data(), CablePolyline{flat.data(), static_cast<int>(cable.size())})) {
      best.verdict = CandidateVerdict::CableCollision;
      continue;
    }
    best.verdict = CandidateVerdict::Kept;
    best.grasp = static_cast<int>(g);
    best.q = solutions[g];
    break;
  }
  return best;
}

}  // namespace

Eigen::Vector3d sliderPosition(const Eigen::Isometry3d& tool_pose, const Eigen::Vector3d& tail,
                               const SliderPlacement& placement, double z_min) {
  Eigen::Vector3d p = tool_pose * tail + tool_pose.linear() * placement.in_tool;
  p.z() = std::max(p.z() + placement.lift, z_min);
  return p;
}

SliderCandidates sliderCandidates(CollisionScene& scene, const SliderCandidateRequest& request) {
  const RobotModel& model = scene.model();
  const ArmChain& arm = model.arm(request.slider_arm);
  const int dof = arm.dof();
  const int offset = model.armOffset(request.slider_arm);
  const size_t n = request.tool_poses.size();
  if (request.all_arms.size() != n) throw std::invalid_argument("all_arms: one configuration per tool pose");
  if (static_cast<int>(request.seed.size()) != dof) throw std::invalid_argument("seed: wrong size");
  if (request.tcp_in_slider.empty()) throw std::invalid_argument("tcp_in_slider: no slider grasps");
  if (request.placements.empty()) throw std::invalid_argument("placements: none given");
  for (const SliderPlacement& placement : request.placements) {
    if (!(placement.in_tool.norm() > 1e-6) || !placement.in_tool.allFinite() || !std::isfinite(placement.lift)) {
      throw std::invalid_argument("placements: every T -> S offset must be finite and non-zero");
    }
  }

  SliderCandidates out;
  out.positions.resize(n);
  out.slider_poses.resize(n);
  out.grasp.assign(n, -1);
  out.placement.assign(n, -1);
  out.cables.resize(n);
  out.q.assign(n, {});
  out.verdict.assign(n, CandidateVerdict::NoIk);
  scene.attachObject(request.slider_object, request.slider_arm, request.slider_in_tcp, request.touch_links);
  std::vector<double> previous = request.seed;
  int previous_placement = 0;
  IkOptions relaxed_ik = request.ik;
  relaxed_ik.max_attempts = std::min(request.ik.max_attempts, request.relaxed_ik_attempts);
  const int placements = static_cast<int>(request.placements.size());
  for (size_t i = 0; i < n; ++i) {
    if (request.all_arms[i].size() != static_cast<size_t>(scene.totalArmDof())) {
      throw std::invalid_argument("all_arms[" + std::to_string(i) + "]: wrong size");
    }
    const Eigen::Vector3d tail_world = request.tool_poses[i] * request.tail;
    std::vector<int> order{0};
    if (previous_placement != 0) order.push_back(previous_placement);
    for (int k = 1; k < placements; ++k) {
      if (k != previous_placement) order.push_back(k);
    }
    for (size_t attempt = 0; attempt < order.size(); ++attempt) {
      const int k = order[attempt];
      const Eigen::Vector3d p = sliderPosition(request.tool_poses[i], request.tail, request.placements[k],
                                               request.z_min);
      std::vector<Eigen::Vector3d> cable = cableThroughSlider(tail_world, p, request.anchor, request.cable);
      const Eigen::Isometry3d slider = sliderPose(p, cable[2]);  // the hole along the cable leaving S
      CandidateVerdict verdict;
      PlacementTry t;
      if (!cableReaches(tail_world, p, request.anchor, request.cable)) {
        verdict = CandidateVerdict::CableTooShort;
      } else {
        t = tryPlacement(scene, arm, request, slider, cable, request.all_arms[i], offset, previous,
                         Rng::derive(i, static_cast<uint64_t>(k)), k == 0 ? request.ik : relaxed_ik, out);
        verdict = t.verdict;
      }
      if (attempt == 0 || verdict == CandidateVerdict::Kept) {
        out.positions[i] = p;
        out.slider_poses[i] = slider;
        out.cables[i] = std::move(cable);
        out.verdict[i] = verdict;
      }
      if (verdict != CandidateVerdict::Kept) continue;
      out.grasp[i] = t.grasp;
      out.placement[i] = k;
      out.q[i].assign(t.q.data(), t.q.data() + dof);
      previous = out.q[i];
      previous_placement = k;
      break;
    }
  }
  return out;
}

}  // namespace tetherplan
