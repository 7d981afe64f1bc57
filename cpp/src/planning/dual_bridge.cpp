#include "tetherplan/planning/dual_bridge.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "tetherplan/util/rng.hpp"

namespace tetherplan {

namespace {

struct Node {
  Eigen::VectorXd q;
  int parent;
};

// Both arms' joints as one vector: the tool arm's first.
class DualSpace {
 public:
  DualSpace(CollisionScene& scene, const DualBridgeRequest& r)
      : scene_(scene), r_(r), tool_(scene.model().arm(r.tool_arm)), cable_(scene.model().arm(r.cable_arm)),
        tool_dof_(tool_.dof()), dof_(tool_.dof() + cable_.dof()),
        tool_offset_(scene.model().armOffset(r.tool_arm)), cable_offset_(scene.model().armOffset(r.cable_arm)) {}

  int dof() const { return dof_; }
  long checks() const { return checks_; }
  double lower(int j) const { return j < tool_dof_ ? tool_.lower()[j] : cable_.lower()[j - tool_dof_]; }
  double upper(int j) const { return j < tool_dof_ ? tool_.upper()[j] : cable_.upper()[j - tool_dof_]; }

  // Why q is invalid, or empty when it is valid.
  std::string invalidBecause(const Eigen::VectorXd& q) {
    const double* t = q.data();
    const double* c = q.data() + tool_dof_;
    if (!tool_.withinLimits(t)) return "the tool arm is outside its joint limits";
    if (!cable_.withinLimits(c)) return "the cable arm is outside its joint limits";
    const Eigen::Isometry3d slider = cable_.fk(c) * r_.slider_in_tcp;
    const char* why = nullptr;
    if (!heldCablePolyline(r_, tool_.fk(t) * r_.tool_in_tcp, slider, flat_, why)) return why;
    all_ = r_.all_arms;
    std::copy(t, t + tool_dof_, all_.begin() + tool_offset_);
    std::copy(c, c + (dof_ - tool_dof_), all_.begin() + cable_offset_);
    ++checks_;
    if (!scene_.isValid(all_.data(), CablePolyline{flat_.data(), static_cast<int>(flat_.size() / 3)})) {
      return "the arms, the tool, the slider or the cable collide";
    }
    return "";
  }
  bool valid(const Eigen::VectorXd& q) { return invalidBecause(q).empty(); }

  int steps(const Eigen::VectorXd& a, const Eigen::VectorXd& b) const {
    return std::max(1, static_cast<int>(std::ceil((b - a).cwiseAbs().maxCoeff() / r_.resolution - 1e-9)));
  }

  // The straight motion a -> b checked state by state at the resolution (a
  // excluded, b included).
  bool straight(const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
    const int n = steps(a, b);
    for (int k = 1; k <= n; ++k) {
      if (!valid(a + (b - a) * (static_cast<double>(k) / n))) return false;
    }
    return true;
  }

 private:
  CollisionScene& scene_;
  const DualBridgeRequest& r_;
  const ArmChain& tool_;
  const ArmChain& cable_;
  const int tool_dof_, dof_, tool_offset_, cable_offset_;
  long checks_ = 0;
  std::vector<double> all_, flat_;
};

int nearest(const std::vector<Node>& tree, const Eigen::VectorXd& q) {
  int best = 0;
  double best_d = std::numeric_limits<double>::infinity();
  for (int n = 0; n < static_cast<int>(tree.size()); ++n) {
    const double d = (tree[n].q - q).cwiseAbs().maxCoeff();
    if (d < best_d) best = n, best_d = d;
  }
  return best;
}

// Steps of at most the resolution from tree[from] towards `target`, each
// kept as a node while valid, at most `max_steps` of them (all the way
// with a negative one). Returns the last node added (from when none) and
// whether the target was reached.
std::pair<int, bool> extend(DualSpace& space, std::vector<Node>& tree, int from, const Eigen::VectorXd& target,
                            int max_steps) {
  const Eigen::VectorXd a = tree[from].q;
  const int n = space.steps(a, target);
  const int take = max_steps < 0 ? n : std::min(n, max_steps);
  int parent = from;
  for (int k = 1; k <= take; ++k) {
    Eigen::VectorXd q = a + (target - a) * (static_cast<double>(k) / n);
    if (!space.valid(q)) return {parent, false};
    tree.push_back({std::move(q), parent});
    parent = static_cast<int>(tree.size()) - 1;
  }
  return {parent, take == n};
}

std::vector<Eigen::VectorXd> branch(const std::vector<Node>& tree, int tip) {
  std::vector<Eigen::VectorXd> out;
  for (int n = tip; n >= 0; n = tree[n].parent) out.push_back(tree[n].q);
  return out;  // tip first, root last
}

void shortcut(DualSpace& space, std::vector<Eigen::VectorXd>& path, int rounds, Rng& rng) {
  for (int round = 0; round < rounds && path.size() > 2; ++round) {
    const int a = static_cast<int>(rng.uniform() * path.size());
    const int b = static_cast<int>(rng.uniform() * path.size());
    const int i = std::min(a, b), j = std::max(a, b);
    if (j - i < 2 || space.steps(path[i], path[j]) >= j - i) continue;
    if (!space.straight(path[i], path[j])) continue;
    const Eigen::VectorXd from = path[i], to = path[j];
    const int n = space.steps(from, to);
    std::vector<Eigen::VectorXd> direct;
    for (int k = 1; k < n; ++k) direct.push_back(from + (to - from) * (static_cast<double>(k) / n));
    path.erase(path.begin() + i + 1, path.begin() + j);
    path.insert(path.begin() + i + 1, direct.begin(), direct.end());
  }
}

}  // namespace

DualBridgeResult planDualBridge(CollisionScene& scene, const DualBridgeRequest& r) {
  const auto started = std::chrono::steady_clock::now();
  if (r.tool_arm == r.cable_arm) throw std::invalid_argument("tool_arm and cable_arm must be different arms");
  if (!(r.resolution > 0.0)) throw std::invalid_argument("resolution must be positive");
  if (static_cast<int>(r.all_arms.size()) != scene.totalArmDof()) throw std::invalid_argument("all_arms: wrong size");
  DualSpace space(scene, r);
  const int dof = space.dof();
  if (static_cast<int>(r.start.size()) != dof || static_cast<int>(r.goal.size()) != dof) {
    throw std::invalid_argument("start/goal: expected " + std::to_string(dof) + " joints (tool arm, then cable arm)");
  }
  const Eigen::VectorXd start = Eigen::Map<const Eigen::VectorXd>(r.start.data(), dof);
  const Eigen::VectorXd goal = Eigen::Map<const Eigen::VectorXd>(r.goal.data(), dof);
  DualBridgeResult result;
  for (const auto& [q, status, what] : {std::tuple{&start, PlanStatus::InvalidStart, "start"},
                                        std::tuple{&goal, PlanStatus::InvalidGoal, "goal"}}) {
    const std::string why = space.invalidBecause(*q);
    if (!why.empty()) {
      result.status = status;
      result.reason = std::string("the ") + what + " is invalid: " + why;
      result.validity_checks = space.checks();
      return result;
    }
  }
  constexpr int kExtendSteps = 8;
  Rng rng(r.seed);
  if (space.straight(start, goal)) {
    const int n = space.steps(start, goal);
    for (int k = 1; k <= n; ++k) {
      const Eigen::VectorXd q = start + (goal - start) * (static_cast<double>(k) / n);
      result.q.emplace_back(q.data(), q.data() + dof);
    }
    result.success = true;
    result.status = PlanStatus::Ok;
    result.validity_checks = space.checks();
    return result;
  }
  std::vector<Node> trees[2] = {{{start, -1}}, {{goal, -1}}};
  int meet[2] = {-1, -1};
  Eigen::VectorXd target(dof);
  // Iterations are bounded as well as nodes: where the bounds leave the
  // start or goal almost no room, extensions fail and nodes hardly grow.
  for (int iteration = 0; static_cast<int>(trees[0].size() + trees[1].size()) < r.max_nodes &&
                          iteration < 2 * r.max_nodes;
       ++iteration) {
    if (std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count() > r.time_limit) break;
    const int a = iteration % 2, b = 1 - a;
    for (int j = 0; j < dof; ++j) target[j] = rng.uniform(space.lower(j), space.upper(j));
    const int from = nearest(trees[a], target);
    const int tip = extend(space, trees[a], from, target, kExtendSteps).first;
    if (tip == from) continue;
    // The other tree straight towards the new node, as far as it is valid.
    const Eigen::VectorXd tip_q = trees[a][tip].q;
    const auto [other_tip, met] = extend(space, trees[b], nearest(trees[b], tip_q), tip_q, -1);
    if (met) {
      meet[a] = tip;
      meet[b] = other_tip;
      break;
    }
  }
  result.nodes = static_cast<int>(trees[0].size() + trees[1].size());
  result.validity_checks = space.checks();
  if (meet[0] < 0) {
    std::ostringstream why;
    why << "no motion of both arms within " << result.nodes << " nodes / " << r.time_limit << " s";
    result.reason = why.str();
    return result;
  }
  std::vector<Eigen::VectorXd> path = branch(trees[0], meet[0]);
  std::reverse(path.begin(), path.end());
  const std::vector<Eigen::VectorXd> to_goal = branch(trees[1], meet[1]);
  // The meeting node is in both branches (the last step reached it exactly).
  path.insert(path.end(), to_goal.begin() + 1, to_goal.end());
  Rng shortcut_rng(Rng::derive(r.seed, 1));
  shortcut(space, path, r.shortcut_rounds, shortcut_rng);
  for (size_t k = 1; k < path.size(); ++k) result.q.emplace_back(path[k].data(), path[k].data() + dof);
  result.success = true;
  result.status = PlanStatus::Ok;
  result.validity_checks = space.checks();
  return result;
}

}  // namespace tetherplan
