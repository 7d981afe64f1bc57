#include "tetherplan/planning/plan_arm.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstring>
#include <functional>
#include <memory>
#include <set>
#include <sstream>
#include <stdexcept>
#include <unordered_set>

#include <ompl/base/MotionValidator.h>
#include <ompl/base/ProblemDefinition.h>
#include <ompl/base/SpaceInformation.h>
#include <ompl/base/StateSampler.h>
#include <ompl/base/spaces/RealVectorStateSpace.h>
#include <ompl/geometric/PathGeometric.h>
#include <ompl/geometric/planners/rrt/RRTConnect.h>
#include <ompl/util/Console.h>

#include "nearest_neighbors.hpp"
#include "tetherplan/util/checks.hpp"
#include "tetherplan/util/rng.hpp"

namespace ob = ompl::base;
namespace og = ompl::geometric;

namespace tetherplan {
namespace {

using Config = std::vector<double>;
using Validity = std::function<bool(const double*)>;

// The most steps one checked state may prove valid on either side of it: a
// longer reach would widen every query's search for what is near.
constexpr int kMaxFreeSteps = 8;

double* values(ob::State* s) { return s->as<ob::RealVectorStateSpace::StateType>()->values; }
const double* values(const ob::State* s) {
  return s->as<ob::RealVectorStateSpace::StateType>()->values;
}

class SeededSampler : public ob::StateSampler {
 public:
  SeededSampler(const ob::StateSpace* space, std::uint64_t seed)
      : ob::StateSampler(space), rng_(seed),
        bounds_(space->as<ob::RealVectorStateSpace>()->getBounds()) {}

  void sampleUniform(ob::State* state) override {
    double* v = values(state);
    for (size_t i = 0; i < bounds_.low.size(); ++i) v[i] = rng_.uniform(bounds_.low[i], bounds_.high[i]);
  }
  void sampleUniformNear(ob::State* state, const ob::State* near, double distance) override {
    double* v = values(state);
    const double* c = values(near);
    for (size_t i = 0; i < bounds_.low.size(); ++i) {
      v[i] = rng_.uniform(std::max(bounds_.low[i], c[i] - distance),
                          std::min(bounds_.high[i], c[i] + distance));
    }
  }
  void sampleGaussian(ob::State* state, const ob::State* mean, double stddev) override {
    double* v = values(state);
    const double* c = values(mean);
    for (size_t i = 0; i < bounds_.low.size(); ++i) {
      const double u1 = std::max(rng_.uniform(), 1e-300), u2 = rng_.uniform();
      const double g = std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * M_PI * u2);
      v[i] = std::min(std::max(c[i] + stddev * g, bounds_.low[i]), bounds_.high[i]);
    }
  }

 private:
  Rng rng_;
  ob::RealVectorBounds bounds_;
};

// States of this query already found valid, by their exact joint values:
// the planners ask again about states they hold (a tree's nodes as the far
// end of the next motion, a path's waypoints when shortcutting), and the
// answer cannot have changed.
class KnownValid {
 public:
  bool contains(const double* q, int dof) const { return set_.count(key(q, dof)) > 0; }
  void insert(const double* q, int dof) { set_.insert(key(q, dof)); }

 private:
  using Key = std::array<double, kMaxArmDof>;  // zero beyond the arm's joints
  static Key key(const double* q, int dof) {
    Key k{};
    std::copy(q, q + dof, k.begin());
    return k;
  }
  struct Hash {
    std::size_t operator()(const Key& key) const {
      std::uint64_t h = 1469598103934665603ull;
      for (double x : key) {
        std::uint64_t bits;
        std::memcpy(&bits, &x, sizeof bits);
        h = (h ^ bits) * 1099511628211ull;
      }
      return static_cast<std::size_t>(h ^ (h >> 29));
    }
  };
  std::unordered_set<Key, Hash> set_;
};

// Checks the very states that discretisation will later emit, so a path that
// passes here is valid state by state. A checked state also says how many
// steps on either side of it are proved valid (FreeSteps), and those are
// not checked again: the same verdicts, fewer checks.
class MotionCheck {
 public:
  // -1 when q collides, else how many steps of `step` (per joint) from q
  // are proved valid.
  using FreeSteps = std::function<int(const double* q, const double* step)>;

  MotionCheck(int dof, double resolution, Validity valid, FreeSteps free_steps)
      : dof_(dof), resolution_(resolution), valid_(std::move(valid)), free_steps_(std::move(free_steps)),
        q_(dof), step_(dof) {}

  // One state, answered from the known states where it is one of them.
  bool state(const double* q) {
    if (known_.contains(q, dof_)) return true;
    if (!valid_(q)) return false;
    known_.insert(q, dof_);
    return true;
  }
  void markValid(const double* q) { known_.insert(q, dof_); }

  // The states a + k/steps (b - a), k = 1..steps. Asked for the last valid
  // one, in order from a; otherwise the far end first, then by bisection,
  // so that a motion that collides anywhere is found out after a few
  // checks: the same states either way, so the same answer.
  bool motion(const double* a, const double* b, double* last_valid_fraction) {
    const int steps = stepsBetween(a, b, dof_, resolution_);
    for (int j = 0; j < dof_; ++j) step_[j] = std::abs(b[j] - a[j]) / steps;
    // -1 when state k collides, else how many states on either side of it are valid.
    auto free_at = [&](int k) {
      if (k == steps) {
        if (known_.contains(b, dof_)) return 0;
        const int free = free_steps_(b, step_.data());
        if (free >= 0) known_.insert(b, dof_);
        return free;
      }
      const double t = static_cast<double>(k) / steps;
      for (int j = 0; j < dof_; ++j) q_[j] = a[j] + t * (b[j] - a[j]);
      return free_steps_(q_.data(), step_.data());
    };
    if (last_valid_fraction) {
      for (int k = 1; k <= steps;) {
        const int free = free_at(k);
        if (free < 0) {
          *last_valid_fraction = static_cast<double>(k - 1) / steps;
          return false;
        }
        k += free + 1;
      }
      return true;
    }
    proved_.assign(steps + 1, 0);
    for (int k : bisectionOrder(steps)) {
      if (proved_[k]) continue;
      const int free = free_at(k);
      if (free < 0) return false;
      std::fill(proved_.begin() + std::max(1, k - free), proved_.begin() + std::min(steps, k + free) + 1, 1);
    }
    return true;
  }

 private:
  // steps, then the midpoints of ever finer halves of [0, steps], each of
  // 1..steps - 1 once; cached per step count.
  const std::vector<int>& bisectionOrder(int steps) {
    if (static_cast<int>(orders_.size()) <= steps) orders_.resize(steps + 1);
    std::vector<int>& order = orders_[steps];
    if (!order.empty()) return order;
    order.push_back(steps);
    std::vector<std::pair<int, int>> spans{{0, steps}};
    for (size_t i = 0; i < spans.size(); ++i) {
      const auto [lo, hi] = spans[i];
      if (hi - lo < 2) continue;
      const int mid = lo + (hi - lo) / 2;
      order.push_back(mid);
      spans.emplace_back(lo, mid);
      spans.emplace_back(mid, hi);
    }
    return order;
  }

  std::vector<std::vector<int>> orders_;
  int dof_;
  double resolution_;
  Validity valid_;
  FreeSteps free_steps_;
  KnownValid known_;
  Config q_, step_;
  std::vector<char> proved_;
};

// OMPL's view of the motion check.
class ResolutionMotionValidator : public ob::MotionValidator {
 public:
  ResolutionMotionValidator(const ob::SpaceInformationPtr& si, int dof, MotionCheck& check)
      : ob::MotionValidator(si), dof_(dof), check_(check) {}

  bool checkMotion(const ob::State* s1, const ob::State* s2) const override {
    return check_.motion(values(s1), values(s2), nullptr);
  }
  bool checkMotion(const ob::State* s1, const ob::State* s2,
                   std::pair<ob::State*, double>& last_valid) const override {
    double fraction = 0.0;
    const bool ok = check_.motion(values(s1), values(s2), &fraction);
    if (!ok) {
      if (last_valid.first != nullptr) {
        double* out = values(last_valid.first);
        for (int j = 0; j < dof_; ++j) out[j] = values(s1)[j] + fraction * (values(s2)[j] - values(s1)[j]);
      }
      last_valid.second = fraction;
    }
    return ok;
  }

 private:
  int dof_;
  MotionCheck& check_;
};

// RRT-Connect whose trees find nearest neighbours in a k-d tree (OMPL's
// GNAT, its default, picks pivots with its own process-global RNG; its
// linear scan grows with the tree).
class KdRrtConnect : public og::RRTConnect {
 public:
  KdRrtConnect(const ob::SpaceInformationPtr& si, int dof) : og::RRTConnect(si) {
    auto coordinates = [](Motion* const& m) -> const double* { return values(m->state); };
    tStart_ = std::make_shared<KdNearestNeighbors<Motion*>>(dof, coordinates);
    tGoal_ = std::make_shared<KdNearestNeighbors<Motion*>>(dof, coordinates);
  }
  int nodes() const { return static_cast<int>(tStart_->size() + tGoal_->size()); }
};

std::string describeLimits(const ArmChain& arm, const Config& q, const char* what) {
  for (int j = 0; j < arm.dof(); ++j) {
    if (q[j] < arm.lower()[j] || q[j] > arm.upper()[j]) {
      std::ostringstream out;
      out << what << " is outside the planning limits: joint " << arm.jointNames()[j] << " = "
          << q[j] << " not in [" << arm.lower()[j] << ", " << arm.upper()[j] << "]";
      return out.str();
    }
  }
  return "";
}

std::string describePairs(const std::vector<NamePair>& pairs) {
  std::string out;
  for (const NamePair& p : pairs) out += (out.empty() ? "" : ", ") + p.first + " - " + p.second;
  return out;
}

// Random pairs of waypoints joined where the straight motion between them
// is free. A pair found blocked stays blocked until the path changes, so it
// is not checked again (the same draws, the same path, fewer checks); the
// first and last waypoints never change, and `ends_blocked` says their
// motion is known to collide.
void shortcut(std::vector<Config>& path, int rounds, Rng& rng, MotionCheck& motion, bool ends_blocked) {
  std::set<std::pair<int, int>> blocked;
  for (int r = 0; r < rounds && path.size() > 2; ++r) {
    const int n = static_cast<int>(path.size());
    int i = static_cast<int>(rng.uniform() * n);
    int j = static_cast<int>(rng.uniform() * n);
    if (i > j) std::swap(i, j);
    if (j - i < 2) continue;
    if ((ends_blocked && i == 0 && j == n - 1) || blocked.count({i, j})) continue;
    if (motion.motion(path[i].data(), path[j].data(), nullptr)) {
      path.erase(path.begin() + i + 1, path.begin() + j);
      blocked.clear();
    } else {
      blocked.insert({i, j});
    }
  }
}

std::vector<Config> discretize(const std::vector<Config>& waypoints, int dof, double resolution) {
  std::vector<Config> out{waypoints.front()};
  for (size_t w = 1; w < waypoints.size(); ++w) {
    const Config& a = waypoints[w - 1];
    const Config& b = waypoints[w];
    const int steps = stepsBetween(a.data(), b.data(), dof, resolution);
    for (int k = 1; k <= steps; ++k) {
      const double t = static_cast<double>(k) / steps;
      Config q(dof);
      for (int j = 0; j < dof; ++j) q[j] = a[j] + t * (b[j] - a[j]);
      out.push_back(q);
    }
  }
  return out;
}

// The planned arm's states checked against every context (the other arms
// held, or each state of their sweep), with the cable behind the held tool
// when the request asks for it.
class ArmStates {
 public:
  ArmStates(CollisionScene& scene, const PlanRequest& request)
      : scene_(scene), request_(request), arm_(scene.model().arm(request.arm)), dof_(arm_.dof()),
        offset_(scene.model().armOffset(request.arm)),
        contexts_(request.other_path.empty() ? std::vector<Config>{request.all_arms} : request.other_path) {}

  // Every pair, in every context: for the start and the goal.
  bool valid(const double* q) { return check(q, false); }
  // Only the pairs that move with the planned arm: valid once the start
  // has passed valid(), since every other pair is then known free in each
  // context.
  bool validMoving(const double* q) { return check(q, true); }
  // validMoving, with how many steps of `step` from q are proved valid in
  // every context (none with a cable, which moves with the tool in a way
  // the scene does not bound).
  int freeStepsMoving(const double* q, const double* step) {
    if (request_.cable_length > 0.0) return validMoving(q) ? 0 : -1;
    int free = kMaxFreeSteps;
    for (const Config& context : contexts_) {
      buffer_ = context;
      std::copy(q, q + dof_, buffer_.begin() + offset_);
      free = std::min(free, scene_.freeStepsMoving(buffer_.data(), request_.arm, step, free));
      if (free < 0) return -1;
    }
    return free;
  }

  // The colliding pairs at q (the cable along its first stretch), for the
  // reason a person reads.
  std::string explain(const Config& q) {
    const CablePolyline cable = cableFor(q.data());
    for (const Config& context : contexts_) {
      buffer_ = context;
      std::copy(q.begin(), q.end(), buffer_.begin() + offset_);
      const auto pairs = scene_.collisions(buffer_.data(), cable);
      if (!pairs.empty()) return describePairs(pairs);
    }
    if (request_.cable_length > 0.0 && cable.count == 0) {
      return std::string("the room behind the tail ends below the slider's lowest height or beyond the cable arm's reach");
    }
    if (!request_.cable_alternatives_in_tcp.empty()) {
      return std::string("the cable behind the tail along every one of its ") +
             std::to_string(1 + request_.cable_alternatives_in_tcp.size()) + " stretches";
    }
    return std::string("unknown pair");
  }

 private:
  bool check(const double* q, bool moving_only) {
    if (!(request_.cable_length > 0.0)) return checkWith(q, CablePolyline{}, moving_only);
    const auto& alternatives = request_.cable_alternatives_in_tcp;
    if (alternatives.empty()) {
      const CablePolyline cable = cableFor(q, 0);
      return cable.count > 0 && checkWith(q, cable, moving_only);
    }
    // The robot alone first: most invalid states fail there, before the
    // stretches are tried one by one.
    if (!checkWith(q, CablePolyline{}, moving_only)) return false;
    const int stretches = 1 + static_cast<int>(alternatives.size());
    for (int k = 0; k < stretches; ++k) {
      // The stretch that was clear last is likeliest clear at a nearby
      // state; any one clear makes the state valid, so the order changes
      // the cost, never the answer.
      const int d = (last_clear_ + k) % stretches;
      const CablePolyline cable = cableFor(q, d);
      if (cable.count > 0 && checkWith(q, cable, moving_only)) {
        last_clear_ = d;
        return true;
      }
    }
    return false;
  }

  bool checkWith(const double* q, const CablePolyline& cable, bool moving_only) {
    for (const Config& context : contexts_) {
      buffer_ = context;
      std::copy(q, q + dof_, buffer_.begin() + offset_);
      const bool ok = moving_only ? scene_.isValidMoving(buffer_.data(), cable, request_.arm)
                                  : scene_.isValid(buffer_.data(), cable);
      if (!ok) return false;
    }
    return true;
  }

  // The cable behind the held tool for arm joints q along stretch d (0:
  // cable_length υ, k > 0: alternative k - 1); none unless asked for, and
  // an empty one (count 0) when the stretch's slider end is too low or out
  // of the cable arm's reach.
  CablePolyline cableFor(const double* q, int d = 0) {
    if (!(request_.cable_length > 0.0)) return CablePolyline{};
    const Eigen::Isometry3d tcp = arm_.fk(q);
    const Eigen::Vector3d t = tcp * request_.cable_tail_in_tcp;
    const Eigen::Vector3d offset = d == 0 ? Eigen::Vector3d(request_.cable_length * request_.cable_normal_in_tcp.normalized())
                                          : request_.cable_alternatives_in_tcp[d - 1];
    const Eigen::Vector3d s = t + tcp.linear() * offset;
    const bool out_of_reach =
        request_.cable_reach_radius > 0.0 && (s - request_.cable_reach_center).norm() > request_.cable_reach_radius;
    if (s.z() < request_.cable_min_slider_z || out_of_reach) return CablePolyline{cable_points_.data(), 0};
    const Eigen::Vector3d& b = request_.cable_anchor;
    cable_points_ = {t.x(), t.y(), t.z(), s.x(), s.y(), s.z(), b.x(), b.y(), b.z()};
    return CablePolyline{cable_points_.data(), 3};
  }

  CollisionScene& scene_;
  const PlanRequest& request_;
  const ArmChain& arm_;
  const int dof_, offset_;
  const std::vector<Config> contexts_;
  Config buffer_;
  std::array<double, 9> cable_points_{};
  int last_clear_ = 0;
};

void checkRequest(const CollisionScene& scene, const PlanRequest& request, int dof) {
  requireFiniteVector(request.start, dof, "start");
  requireFiniteVector(request.goal, dof, "goal");
  requireFiniteVector(request.all_arms, scene.totalArmDof(), "configuration of the other arms");
  for (size_t k = 0; k < request.other_path.size(); ++k) {
    requireFiniteVector(request.other_path[k], scene.totalArmDof(), "other_path[" + std::to_string(k) + "]");
  }
  if (!(request.resolution > 0.0) || !(request.time_limit > 0.0) || request.max_nodes < 2) {
    throw std::invalid_argument("resolution and time_limit must be positive, max_nodes at least 2");
  }
}

// The arm's joint space within its planning limits, sampled from the
// request's seed, every state and motion checked by `check`.
ob::SpaceInformationPtr makeSpace(const ArmChain& arm, const PlanRequest& request, MotionCheck& check) {
  const int dof = arm.dof();
  auto space = std::make_shared<ob::RealVectorStateSpace>(dof);
  ob::RealVectorBounds bounds(dof);
  for (int j = 0; j < dof; ++j) {
    bounds.setLow(j, arm.lower()[j]);
    bounds.setHigh(j, arm.upper()[j]);
  }
  space->setBounds(bounds);
  const std::uint64_t seed = request.seed;
  space->setStateSamplerAllocator([seed](const ob::StateSpace* s) -> ob::StateSamplerPtr {
    return std::make_shared<SeededSampler>(s, seed);
  });
  auto si = std::make_shared<ob::SpaceInformation>(space);
  si->setStateValidityChecker([&check](const ob::State* s) { return check.state(values(s)); });
  si->setMotionValidator(std::make_shared<ResolutionMotionValidator>(si, dof, check));
  si->setup();
  return si;
}

// RRT-Connect from start to goal within the node budget (the time limit
// a safety), then our seeded shortcutting; false when it found no exact
// solution. `nodes` is what the trees grew to.
bool rrtConnect(const ob::SpaceInformationPtr& si, MotionCheck& motion, const PlanRequest& request, int dof,
                std::vector<Config>& waypoints, int& nodes) {
  ompl::msg::setLogLevel(ompl::msg::LOG_NONE);
  ob::ScopedState<> start(si->getStateSpace()), goal(si->getStateSpace());
  for (int j = 0; j < dof; ++j) {
    start[j] = request.start[j];
    goal[j] = request.goal[j];
  }
  auto problem = std::make_shared<ob::ProblemDefinition>(si);
  problem->setStartAndGoalStates(start, goal);
  auto planner = std::make_shared<KdRrtConnect>(si, dof);
  planner->setProblemDefinition(problem);
  planner->setup();
  const KdRrtConnect& trees = *planner;
  const ob::PlannerStatus status = planner->solve(ob::plannerOrTerminationCondition(
      ob::timedPlannerTerminationCondition(request.time_limit),
      ob::PlannerTerminationCondition([&trees, &request] { return trees.nodes() >= request.max_nodes; })));
  nodes = planner->nodes();
  if (status != ob::PlannerStatus::EXACT_SOLUTION) return false;
  auto* path = problem->getSolutionPath()->as<og::PathGeometric>();
  for (const ob::State* s : path->getStates()) waypoints.emplace_back(values(s), values(s) + dof);
  Rng rng(Rng::derive(request.seed, 1));
  // Planning started because the straight motion from start to goal collides.
  shortcut(waypoints, request.shortcut_rounds, rng, motion, true);
  return true;
}

}  // namespace

int stepsBetween(const double* a, const double* b, int dof, double resolution) {
  double largest = 0.0;
  for (int j = 0; j < dof; ++j) largest = std::max(largest, std::abs(b[j] - a[j]));
  return std::max(1, static_cast<int>(std::ceil(largest / resolution - 1e-9)));
}

PlanResult planArm(CollisionScene& scene, const PlanRequest& request) {
  const auto started = std::chrono::steady_clock::now();
  const ArmChain& arm = scene.model().arm(request.arm);
  const int dof = arm.dof();
  checkRequest(scene, request, dof);
  PlanResult result;
  const std::uint64_t checks_before = scene.checkCount();
  auto finish = [&](PlanStatus status, const std::string& reason) {
    result.status = status;
    result.success = status == PlanStatus::Ok;
    result.reason = reason;
    result.validity_checks = scene.checkCount() - checks_before;
    result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
    return result;
  };
  ArmStates states(scene, request);

  struct End {
    const Config* q;
    const char* what;
    PlanStatus out_of_limits, in_collision;
  };
  for (const End& end : {End{&request.start, "start", PlanStatus::StartOutOfLimits, PlanStatus::StartInCollision},
                         End{&request.goal, "goal", PlanStatus::GoalOutOfLimits, PlanStatus::GoalInCollision}}) {
    const std::string limits = describeLimits(arm, *end.q, end.what);
    if (!limits.empty()) return finish(end.out_of_limits, limits);
    if (!states.valid(end.q->data())) {
      return finish(end.in_collision, std::string(end.what) + " is in collision: " + states.explain(*end.q));
    }
  }

  // Start and goal have passed every pair: from here on only the planned
  // arm's pairs change.
  MotionCheck motion(
      dof, request.resolution, [&states](const double* q) { return states.validMoving(q); },
      [&states](const double* q, const double* step) { return states.freeStepsMoving(q, step); });
  motion.markValid(request.start.data());
  motion.markValid(request.goal.data());
  std::vector<Config> waypoints;
  if (motion.motion(request.start.data(), request.goal.data(), nullptr)) {
    waypoints = {request.start, request.goal};
    result.direct = true;
  } else if (!rrtConnect(makeSpace(arm, request, motion), motion, request, dof, waypoints, result.nodes)) {
    std::ostringstream why;
    why << "no path found within " << result.nodes << " tree nodes / " << request.time_limit << " s (RRT-Connect)";
    return finish(PlanStatus::NoPath, why.str());
  }
  result.waypoints = static_cast<int>(waypoints.size());
  result.path = discretize(waypoints, dof, request.resolution);
  return finish(PlanStatus::Ok, "");
}

}  // namespace tetherplan
