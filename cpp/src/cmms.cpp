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

// Slider frame at p with its z axis (the cable hole) along p -> anchor.
Eigen::Isometry3d sliderPose(const Eigen::Vector3d& p, const Eigen::Vector3d& anchor) {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  Eigen::Vector3d dir = anchor - p;
  if (dir.norm() > 1e-9) {
    pose.linear() = Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), dir.normalized()).toRotationMatrix();
  }
  pose.translation() = p;
  return pose;
}

int armOffset(const RobotModel& model, const std::string& arm) {
  int offset = 0;
  for (const std::string& name : model.armNames()) {
    if (name == arm) return offset;
    offset += model.arm(name).dof();
  }
  throw std::invalid_argument("unknown arm '" + arm + "'");
}

}  // namespace

SliderCandidates sliderCandidates(CollisionScene& scene, const SliderCandidateRequest& request) {
  const RobotModel& model = scene.model();
  const ArmChain& arm = model.arm(request.slider_arm);
  const int dof = arm.dof();
  const int offset = armOffset(model, request.slider_arm);
  const size_t n = request.tool_poses.size();
  if (request.all_arms.size() != n) throw std::invalid_argument("all_arms: one configuration per tool pose");
  if (static_cast<int>(request.seed.size()) != dof) throw std::invalid_argument("seed: wrong size");
  if (request.tcp_in_slider.empty()) throw std::invalid_argument("tcp_in_slider: no slider grasps");
  if (!(request.alpha_s > 0.0)) throw std::invalid_argument("alpha_s must be positive");

  SliderCandidates out;
  out.positions.resize(n);
  out.slider_poses.resize(n);
  out.grasp.assign(n, -1);
  out.q.assign(n, {});
  out.verdict.assign(n, CandidateVerdict::NoIk);
  scene.attachObject(request.slider_object, request.slider_arm, request.slider_in_tcp, request.touch_links);
  std::vector<double> previous = request.seed;
  const size_t grasps = request.tcp_in_slider.size();
  std::vector<size_t> order(grasps);
  std::vector<double> distance(grasps);
  std::vector<Eigen::VectorXd> solutions(grasps);
  std::vector<bool> solved(grasps);
  for (size_t i = 0; i < n; ++i) {
    if (request.all_arms[i].size() != static_cast<size_t>(scene.totalArmDof())) {
      throw std::invalid_argument("all_arms[" + std::to_string(i) + "]: wrong size");
    }
    const Eigen::Vector3d p = sliderPosition(request.tool_poses[i], request.tail, request.tail_normal,
                                             request.alpha_s, request.z_min);
    const Eigen::Isometry3d slider = sliderPose(p, request.anchor);
    out.positions[i] = p;
    out.slider_poses[i] = slider;
    // Solve every grasp from the previous solution, then try the nearest first.
    for (size_t g = 0; g < grasps; ++g) {
      const IkResult r = solveIk(arm, slider * request.tcp_in_slider[g], previous.data(),
                                 Rng::derive(i, g), request.ik);
      ++out.ik_calls;
      solved[g] = r.success;
      if (r.success) {
        solutions[g] = r.q;
        distance[g] = (r.q - Eigen::Map<const Eigen::VectorXd>(previous.data(), dof)).norm();
      } else {
        distance[g] = INFINITY;
      }
    }
    std::iota(order.begin(), order.end(), 0);
    std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) { return distance[a] < distance[b]; });
    const Eigen::Vector3d tail_world = request.tool_poses[i] * request.tail;
    const double cable[] = {tail_world.x(), tail_world.y(), tail_world.z(), p.x(), p.y(), p.z(),
                            request.anchor.x(), request.anchor.y(), request.anchor.z()};
    std::vector<double> all = request.all_arms[i];
    for (size_t g : order) {
      if (!solved[g]) break;
      std::copy(solutions[g].data(), solutions[g].data() + dof, all.begin() + offset);
      ++out.collision_checks;
      if (!scene.isValid(all.data(), CablePolyline{})) {
        if (out.verdict[i] == CandidateVerdict::NoIk) out.verdict[i] = CandidateVerdict::ArmCollision;
        continue;
      }
      ++out.collision_checks;
      if (!scene.isValid(all.data(), CablePolyline{cable, 3})) {
        out.verdict[i] = CandidateVerdict::CableCollision;
        continue;
      }
      out.verdict[i] = CandidateVerdict::Kept;
      out.grasp[i] = static_cast<int>(g);
      out.q[i].assign(solutions[g].data(), solutions[g].data() + dof);
      previous = out.q[i];
      break;
    }
  }
  return out;
}

}  // namespace tetherplan
