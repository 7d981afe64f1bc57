// How far an arm may move from a valid configuration before anything can
// collide: a lower bound on every moving pair's distance (bounding spheres
// where they are apart, the conservative volumes where they meet) against
// a bound on how far a step can move each body. A motion check then skips
// the states that bound proves valid instead of checking each one.
#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "narrow_phase.hpp"
#include "scene_body.hpp"
#include "scene_near.hpp"

namespace tetherplan {

namespace {

// Pair distances are closed-form lower bounds: a step count that only just
// reaches one is not taken.
constexpr double kGapTolerance = 1e-9;

// How far a pair's distance can shrink over k steps, as the smaller of
// k * chain and k * near + k^2 * growth (CollisionScene::Body). A joint
// that moves both bodies moves them together (they both lie below it), so
// only the joints on the way between them count.
struct Closing {
  double chain = 0.0, near = 0.0, growth = 0.0;

  // How far the distance can shrink over k steps.
  double over(double k) const { return std::min(k * chain, k * near + k * k * growth); }

  // The most steps (not rounded) that keep the pair `gap` apart.
  double stepsWithin(double gap) const {
    if (!(gap > 0.0)) return 0.0;
    const double by_chain = chain > 0.0 ? gap / chain : std::numeric_limits<double>::infinity();
    // The positive root of growth k^2 + near k = gap, in the form that
    // does not cancel.
    const double root = std::sqrt(near * near + 4.0 * growth * gap);
    const double by_near = near + root > 0.0 ? 2.0 * gap / (near + root) : std::numeric_limits<double>::infinity();
    return std::max(by_chain, by_near);
  }
};

template <typename Body>
void addJoints(const Body& body, std::uint32_t joints, Closing& out) {
  for (; joints != 0; joints &= joints - 1) {
    const int j = __builtin_ctz(joints);
    out.chain += body.joint_speed[j];
    out.near += body.joint_near[j];
    out.growth += body.joint_growth[j];
  }
}

// One freeStepsMoving query's step and the arm's axes where they are now:
// how fast a pair can close, each body's part worked out on first use.
template <typename Body, typename Axes>
struct StepQuery {
  const Axes& axes;
  const std::vector<Eigen::Isometry3d>& link_poses;
  const double* step;
  int dof;
  std::uint64_t id;

  void nearSpeeds(const Body& body) const {
    if (body.near_query == id) return;
    body.near_query = id;
    double below = 0.0;  // the chain speeds of the joints below j
    for (int j = dof - 1; j >= 0; --j) {
      if (!(body.joint_mask & (1u << j))) continue;
      double radius = 1.0;  // a prismatic joint moves every point by its step
      if (!axes.prismatic[j]) {
        const Eigen::Isometry3d& frame = link_poses[axes.link[j]];
        const Eigen::Vector3d axis = frame.linear() * axes.axis[j];
        radius = axis.cross(body.world_center - frame.translation()).norm() + body.bound_radius;
      }
      body.joint_near[j] = step[j] * radius;
      body.joint_growth[j] = step[j] * below;
      below += body.joint_speed[j];
    }
  }

  Closing closing(const Body& a, const Body& b) const {
    nearSpeeds(a);
    nearSpeeds(b);
    Closing out;
    addJoints(a, a.joint_mask & ~b.joint_mask, out);
    addJoints(b, b.joint_mask & ~a.joint_mask, out);
    return out;
  }
};

void requireStep(const double* step, int dof, int cap) {
  if (cap < 0) throw std::invalid_argument("freeStepsMoving: cap must be >= 0, got " + std::to_string(cap));
  for (int j = 0; j < dof; ++j) {
    if (!(step[j] >= 0.0) || !std::isfinite(step[j])) {
      throw std::invalid_argument("freeStepsMoving: step of joint " + std::to_string(j) +
                                  " must be finite and >= 0, got " + std::to_string(step[j]));
    }
  }
}

template <typename Sphere>
double sphereGap(const Sphere& a, const Sphere& b) {
  const double dx = a.x - b.x, dy = a.y - b.y, dz = a.z - b.z;
  return std::sqrt(dx * dx + dy * dy + dz * dz) - a.r - b.r;
}

}  // namespace

void CollisionScene::rebuildReach() {
  reach_weights_.assign(arm_names_.size(), std::vector<double>(bodies_.size() * kMaxArmDof, 0.0));
  // A body that has stopped moving (a detached object) is moved by no joint.
  for (auto& body : bodies_) body->joint_mask = 0;
  arm_axes_.assign(arm_names_.size(), {});
  for (size_t a = 0; a < arm_names_.size(); ++a) {
    const std::vector<int>& slots = arm_slots_[a];
    ArmAxes& axes = arm_axes_[a];
    axes.link.resize(slots.size());
    axes.axis.resize(slots.size());
    axes.prismatic.resize(slots.size());
    for (size_t j = 0; j < slots.size(); ++j) {
      const bool prismatic = model_.joint(model_.movableJointNames()[slots[j]]).prismatic;
      model_.jointAxis(slots[j], axes.link[j], axes.axis[j]);
      axes.prismatic[j] = prismatic;
      const std::vector<double> reach = model_.reachBelow(slots[j]);
      for (size_t i = 0; i < bodies_.size(); ++i) {
        const Body& body = *bodies_[i];
        const bool attached = body.kind == Body::Kind::Object && body.attached_arm >= 0;
        if (body.kind == Body::Kind::Cable || (!attached && body.kind != Body::Kind::Link)) continue;
        const int link = carrierLink(body);
        if (reach[link] < 0.0) continue;
        // Every point of the body lies within this of its link's origin.
        const double extent = (inCarrier(body) * body.bound_center).norm() + body.bound_radius;
        reach_weights_[a][i * kMaxArmDof + j] = prismatic ? 1.0 : reach[link] + extent;
      }
    }
  }
  reach_dirty_ = false;
}

void CollisionScene::setStepSpeeds(int arm_index, const double* step) {
  const std::uint32_t bit = 1u << arm_index;
  const int dof = static_cast<int>(arm_slots_[arm_index].size());
  const std::vector<double>& weights = reach_weights_[arm_index];
  speeds_.assign(bodies_.size(), 0.0);
  for (int m : moving_) {
    Body& body = *bodies_[m];
    body.joint_mask = 0;
    if (!(body.arms & bit)) continue;
    const double* w = &weights[static_cast<size_t>(m) * kMaxArmDof];
    for (int j = 0; j < dof; ++j) {
      body.joint_speed[j] = w[j] * step[j];
      speeds_[m] += body.joint_speed[j];
      if (w[j] > 0.0) body.joint_mask |= 1u << j;
    }
  }
}

double CollisionScene::bodiesClearance(const Body& a, const Body& b, double enough) {
  for (const auto& [box, other] : {std::pair<const Body*, const Body*>{&a, &b}, {&b, &a}}) {
    if (!isStaticBox(box->world_volumes, box->kind == Body::Kind::Object && box->attached_arm < 0)) continue;
    const double gap = std::sqrt(squaredDistanceToBox(other->world_center, box->world_volumes)) - other->bound_radius;
    if (gap > 0.0) return gap;
  }
  if (!a.pair_maps.empty() || !b.pair_maps.empty()) {
    const double mapped = pairMapBound(a, b);
    if (mapped > 0.0) return mapped;
  }
  const Volumes& volumes_a = posedVolumes(a);
  const Volumes& volumes_b = posedVolumes(b);
  return pairClearance(a.geometry.get(), volumes_a, a.world, b.geometry.get(), volumes_b, b.world, enough,
                       narrow_count_);
}

int CollisionScene::freeStepsMoving(const double* arm_q, const std::string& arm, const double* step, int cap) {
  std::lock_guard<std::mutex> lock(mutex_);
  const int arm_index = armIndexOf(arm);
  const int dof = static_cast<int>(arm_slots_[arm_index].size());
  requireStep(step, dof, cap);
  ++check_count_;
  poseBodies(arm_q);
  poseCable(CablePolyline{});
  if (reach_dirty_) rebuildReach();
  setStepSpeeds(arm_index, step);
  const std::uint32_t bit = 1u << arm_index;
  if (last_hit_a_ != nullptr && ((last_hit_a_->arms | last_hit_b_->arms) & bit) &&
      bodiesCollide(*last_hit_a_, *last_hit_b_)) {
    return -1;
  }
  const StepQuery<Body, ArmAxes> query{arm_axes_[arm_index], link_poses_, step, dof, check_count_};
  // In steps: every pair is at least this many steps of its bodies'
  // closing speed apart. Pairs further than that cannot lower it; once it
  // is below one step the answer is 0 whatever follows, and the rest is a
  // plain validity check.
  double free = cap + 1.0;
  // False when the pair collides; otherwise `free` lowered to what its
  // distance allows. `gap` is the spheres' gap (the pair is measured
  // closer only when they meet).
  auto limit = [&](const Body& a, const Body& b, double gap) {
    if (gap <= 0.0 && free == 0.0) {
      if (!bodiesCollide(a, b)) return true;
      last_hit_a_ = &a;
      last_hit_b_ = &b;
      return false;
    }
    const Closing closing = query.closing(a, b);
    if (gap <= 0.0) {
      // Measured this far apart, the pair leaves `free` where it is.
      gap = bodiesClearance(a, b, closing.over(free) + kGapTolerance);
      if (gap < 0.0) {
        last_hit_a_ = &a;
        last_hit_b_ = &b;
        return false;
      }
    }
    const double steps = closing.stepsWithin(gap - kGapTolerance);
    if (steps < free) {
      free = steps < 1.0 ? 0.0 : steps;
      last_limit_a_ = &a;
      last_limit_b_ = &b;
    }
    return true;
  };
  if (last_limit_a_ != nullptr && ((last_limit_a_->arms | last_limit_b_->arms) & bit)) {
    const Body& a = *last_limit_a_;
    const Body& b = *last_limit_b_;
    if (!limit(a, b, sphereGap(sphereOf(a), sphereOf(b)))) return -1;
  }
  const PairRows& rows = arm_pairs_[arm_index];
  // The packed spheres and speeds sort out the far pairs before any body is touched.
  const double* speeds = speeds_.data();
  for (size_t r = 0; r < rows.first.size(); ++r) {
    const int i = rows.first[r];
    const Sphere sa = spheres_[i];
    const double speed_a = speeds[i];
    for (int k = rows.begin[r]; k < rows.begin[r + 1]; ++k) {
      const int j = rows.second[k];
      const Sphere& sb = spheres_[j];
      const double dx = sa.x - sb.x, dy = sa.y - sb.y, dz = sa.z - sb.z, reach = sa.r + sb.r;
      const double d2 = dx * dx + dy * dy + dz * dz, horizon = reach + (speed_a + speeds[j]) * free;
      if (d2 > horizon * horizon) continue;
      if (!limit(*bodies_[i], *bodies_[j], std::sqrt(d2) - reach)) return -1;
    }
  }
  for (int m : moving_) {
    const Body& body = *bodies_[m];
    if (!(body.arms & bit)) continue;
    const Sphere sm = spheres_[m];
    bool valid = true;
    auto with_static = [&](int s) {
      const Body& a = *bodies_[std::min(m, s)];
      const Body& b = *bodies_[std::max(m, s)];
      if (!keepPair(a, b)) return true;
      valid = limit(a, b, sphereGap(sm, spheres_[s]));
      return valid;
    };
    forStaticNear(body.world_center, body.bound_radius + speeds[m] * free, false, with_static);
    if (!valid) return -1;
  }
  return std::clamp(static_cast<int>(std::ceil(free)) - 1, 0, cap);
}

}  // namespace tetherplan
