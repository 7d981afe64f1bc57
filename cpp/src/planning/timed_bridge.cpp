#include "tetherplan/planning/timed_bridge.hpp"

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
  int index;
  int parent;
};

class Bridge {
 public:
  Bridge(CollisionScene& scene, const TimedBridgeRequest& r)
      : scene_(scene), r_(r), arm_(scene.model().arm(r.arm)), dof_(arm_.dof()),
        offset_(scene.model().armOffset(r.arm)), last_(static_cast<int>(r.others.size()) - 1) {}

  int last() const { return last_; }
  int dof() const { return dof_; }
  long checks() const { return checks_; }

  // The moving arm at q while the other arm is at gap state `index`.
  bool valid(const Eigen::VectorXd& q, int index) {
    if (!arm_.withinLimits(q.data())) return false;
    const Eigen::Isometry3d slider = arm_.fk(q.data()) * r_.slider_in_tcp;
    const char* why = nullptr;
    if (!heldCablePolyline(r_, r_.tool_poses[index], slider, flat_, why)) return false;
    all_ = r_.others[index];
    std::copy(q.data(), q.data() + dof_, all_.begin() + offset_);
    ++checks_;
    return scene_.isValid(all_.data(), CablePolyline{flat_.data(), static_cast<int>(flat_.size() / 3)});
  }

  // Steps from (a, i) that reach (b, j), j >= i: the arm moves evenly, the
  // other arm advances one state per step until j, then waits.
  int stepsTo(const Eigen::VectorXd& a, int i, const Eigen::VectorXd& b, int j) const {
    const double joint = (b - a).cwiseAbs().maxCoeff() / r_.resolution;
    return std::max(static_cast<int>(std::ceil(joint - 1e-9)), j - i);
  }

  // The straight timed motion from (a, i) to (b, j), end included; empty
  // when a state on it is invalid.
  std::vector<Node> straight(const Eigen::VectorXd& a, int i, const Eigen::VectorXd& b, int j) {
    const int steps = stepsTo(a, i, b, j);
    std::vector<Node> out;
    for (int k = 1; k <= steps; ++k) {
      Node n{a + (b - a) * (static_cast<double>(k) / steps), std::min(j, i + k), -1};
      if (!valid(n.q, n.index)) return {};
      out.push_back(std::move(n));
    }
    return out;
  }

 private:
  CollisionScene& scene_;
  const TimedBridgeRequest& r_;
  const ArmChain& arm_;
  const int dof_, offset_, last_;
  long checks_ = 0;
  std::vector<double> all_, flat_;
};

// Shortcuts: replace the stretch between two random states of the path by
// the straight timed motion when that is valid and no longer.
void shortcut(Bridge& bridge, std::vector<Node>& path, int rounds, Rng& rng) {
  for (int round = 0; round < rounds && path.size() > 2; ++round) {
    const int a = static_cast<int>(rng.uniform() * (path.size() - 1));
    const int b = static_cast<int>(rng.uniform() * (path.size() - 1));
    const int i = std::min(a, b), j = std::max(a, b);
    if (j - i < 2) continue;
    const int steps = bridge.stepsTo(path[i].q, path[i].index, path[j].q, path[j].index);
    if (steps >= j - i) continue;
    std::vector<Node> direct = bridge.straight(path[i].q, path[i].index, path[j].q, path[j].index);
    if (direct.empty()) continue;
    path.erase(path.begin() + i + 1, path.begin() + j + 1);
    path.insert(path.begin() + i + 1, direct.begin(), direct.end());
  }
}

// The trees of timed states: `tree` grown from the start forward in time,
// `back` from the goal backward (each of its nodes reaches the goal through
// its parents). Once found: the straight timed motion from tree[found_from]
// to back[found_to] (found_to 0 is the goal itself).
struct Search {
  std::vector<Node> tree;
  std::vector<Node> back;
  std::vector<Node> found;
  int found_from = -1;
  int found_to = -1;
};

// The node nearest (fewest steps) to a target: in the forward tree, among
// those at or before the target's state index, by the steps from the node
// to the target; in the backward tree, at or after it, by the steps from
// the target to the node. -1 when there is none.
int nearestNode(const Bridge& bridge, const std::vector<Node>& tree, const Eigen::VectorXd& target,
                int target_index, bool backward, int& nearest_steps) {
  int nearest = -1;
  nearest_steps = std::numeric_limits<int>::max();
  for (int n = 0; n < static_cast<int>(tree.size()); ++n) {
    const Node& node = tree[n];
    if (backward ? node.index < target_index : node.index > target_index) continue;
    const int steps = backward ? bridge.stepsTo(target, target_index, node.q, node.index)
                               : bridge.stepsTo(node.q, node.index, target, target_index);
    if (steps < nearest_steps) nearest = n, nearest_steps = steps;
  }
  return nearest;
}

// Extends a tree a few steps from `nearest` towards the target: forward,
// the other arm moving on; backward, the other arm's state going back to
// the target's. The index of the last node added (nearest when none was
// valid). Read forward in time, every step moves the arm by at most the
// resolution and the other arm by one state or none.
int extend(Bridge& bridge, std::vector<Node>& tree, int nearest, int nearest_steps, const Eigen::VectorXd& target,
           int target_index, int steps, bool backward) {
  const Node from = tree[nearest];
  const Eigen::VectorXd end = from.q + (target - from.q) * (static_cast<double>(steps) / nearest_steps);
  int parent = nearest;
  for (int k = 1; k <= steps; ++k) {
    const int index = backward ? std::max(target_index, from.index - k) : std::min(target_index, from.index + k);
    Node n{from.q + (end - from.q) * (static_cast<double>(k) / steps), index, parent};
    if (!bridge.valid(n.q, n.index)) break;
    tree.push_back(std::move(n));
    parent = static_cast<int>(tree.size()) - 1;
  }
  return parent;
}

Search growTree(Bridge& bridge, const ArmChain& arm, const TimedBridgeRequest& r, const Eigen::VectorXd& start,
                const Eigen::VectorXd& goal, Rng& rng, std::chrono::steady_clock::time_point started) {
  const int dof = bridge.dof(), last = bridge.last();
  constexpr int kExtendSteps = 8;
  Search search;
  std::vector<Node>& tree = search.tree;
  std::vector<Node>& back = search.back;
  tree.push_back({start, 0, -1});
  back.push_back({goal, last, -1});
  // The backward tree draws from its own stream: the forward tree's draws,
  // and so its growth, are those of a forward search alone.
  Rng back_rng(Rng::derive(r.seed, 1));
  int best_to_goal = std::numeric_limits<int>::max();
  int best_meet = std::numeric_limits<int>::max();
  auto sample = [&](Rng& from, const Eigen::VectorXd& end, int end_index, Eigen::VectorXd& target) {
    if (from.uniform() < 0.1) {
      target = end;
      return end_index;
    }
    for (int j = 0; j < dof; ++j) target[j] = from.uniform(arm.lower()[j], arm.upper()[j]);
    return static_cast<int>(from.uniform() * (last + 1));
  };
  // The straight timed motion between a forward and a backward node, kept in `search` when valid.
  auto meet = [&](int f, int b) {
    std::vector<Node> straight = bridge.straight(tree[f].q, tree[f].index, back[b].q, back[b].index);
    if (straight.empty()) return false;
    search.found = std::move(straight);
    search.found_from = f;
    search.found_to = b;
    return true;
  };
  const double seconds = r.time_limit;
  Eigen::VectorXd target(dof);
  // Iterations are bounded as well as nodes: where the bounds leave the
  // start or goal almost no room, extensions fail and nodes hardly grow.
  for (int iteration = 0; static_cast<int>(tree.size() + back.size()) < r.max_nodes && iteration < 2 * r.max_nodes;
       ++iteration) {
    if (std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count() > seconds) break;
    // Forward: towards a sampled (joints, state) target, now and then the
    // goal; from a new node, the straight timed motion to the goal when it
    // is the nearest yet or every so often, else to the backward tree.
    int target_index = sample(rng, goal, last, target);
    int nearest_steps = 0;
    int nearest = nearestNode(bridge, tree, target, target_index, false, nearest_steps);
    const int steps = nearest < 0 ? 0 : std::min(nearest_steps, kExtendSteps);
    const int tip = steps == 0 ? -1 : extend(bridge, tree, nearest, nearest_steps, target, target_index, steps, false);
    if (tip >= 0 && tip != nearest) {
      const int to_goal = bridge.stepsTo(tree[tip].q, tree[tip].index, goal, last);
      if (to_goal < best_to_goal || iteration % 16 == 0) {
        best_to_goal = std::min(best_to_goal, to_goal);
        if (meet(tip, 0)) break;
      }
      int meet_steps = 0;
      const int b = nearestNode(bridge, back, tree[tip].q, tree[tip].index, true, meet_steps);
      if (b > 0 && meet_steps < best_meet) {
        best_meet = meet_steps;
        if (meet(tip, b)) break;
      }
    }
    // Backward: the same, from the goal back towards the start.
    target_index = sample(back_rng, start, 0, target);
    nearest = nearestNode(bridge, back, target, target_index, true, nearest_steps);
    const int back_steps = nearest < 0 ? 0 : std::min(nearest_steps, kExtendSteps);
    const int back_tip =
        back_steps == 0 ? -1 : extend(bridge, back, nearest, nearest_steps, target, target_index, back_steps, true);
    if (back_tip >= 0 && back_tip != nearest) {
      int meet_steps = 0;
      const int f = nearestNode(bridge, tree, back[back_tip].q, back[back_tip].index, false, meet_steps);
      if (f >= 0 && (meet_steps < best_meet || iteration % 16 == 0)) {
        best_meet = std::min(best_meet, meet_steps);
        if (meet(f, back_tip)) break;
      }
    }
  }
  return search;
}

}  // namespace

TimedBridgeResult planTimedBridge(CollisionScene& scene, const TimedBridgeRequest& r) {
  const auto started = std::chrono::steady_clock::now();
  TimedBridgeResult result;
  if (r.others.size() < 2) throw std::invalid_argument("others: a gap needs at least its start and end states");
  if (r.tool_poses.size() != r.others.size()) throw std::invalid_argument("tool_poses: one per gap state");
  if (!(r.resolution > 0.0)) throw std::invalid_argument("resolution must be positive");
  Bridge bridge(scene, r);
  const int dof = bridge.dof();
  if (static_cast<int>(r.start.size()) != dof || static_cast<int>(r.goal.size()) != dof) {
    throw std::invalid_argument("start/goal: expected " + std::to_string(dof) + " joints");
  }
  for (const auto& all : r.others) {
    if (static_cast<int>(all.size()) != scene.totalArmDof()) throw std::invalid_argument("others: wrong size");
  }
  const Eigen::VectorXd start = Eigen::Map<const Eigen::VectorXd>(r.start.data(), dof);
  const Eigen::VectorXd goal = Eigen::Map<const Eigen::VectorXd>(r.goal.data(), dof);
  const int last = bridge.last();
  if (!bridge.valid(start, 0)) {
    result.status = PlanStatus::InvalidStart;
    result.reason = "the start is invalid at the gap's first state";
    return result;
  }
  if (!bridge.valid(goal, last)) {
    result.status = PlanStatus::InvalidGoal;
    result.reason = "the goal is invalid at the gap's last state";
    return result;
  }
  const ArmChain& arm = scene.model().arm(r.arm);
  Rng rng(r.seed);
  const Search search = growTree(bridge, arm, r, start, goal, rng, started);
  const std::vector<Node>& tree = search.tree;
  const std::vector<Node>& found = search.found;
  const int found_from = search.found_from;
  result.nodes = static_cast<int>(tree.size() + search.back.size());
  if (found_from < 0) {
    result.validity_checks = bridge.checks();
    result.status = PlanStatus::NoPath;
    std::ostringstream why;
    why << "no timed bridge within " << result.nodes << " nodes / " << r.time_limit << " s";
    result.reason = why.str();
    return result;
  }
  std::vector<Node> path;
  for (int n = found_from; n >= 0; n = tree[n].parent) path.push_back(tree[n]);
  std::reverse(path.begin(), path.end());
  path.insert(path.end(), found.begin(), found.end());
  for (int n = search.back[search.found_to].parent; n >= 0; n = search.back[n].parent) path.push_back(search.back[n]);
  shortcut(bridge, path, r.shortcut_rounds, rng);
  for (size_t k = 1; k < path.size(); ++k) {
    result.index.push_back(path[k].index);
    result.q.emplace_back(path[k].q.data(), path[k].q.data() + dof);
  }
  result.success = true;
  result.status = PlanStatus::Ok;
  result.validity_checks = bridge.checks();
  return result;
}

}  // namespace tetherplan
