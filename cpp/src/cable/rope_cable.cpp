#include "tetherplan/cable/rope_cable.hpp"

#include "tetherplan/cable/polyline.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace tetherplan {

namespace {

using Vec3 = Eigen::Vector3d;

const Vec3 kGravity(0.0, 0.0, -9.81);
// Points per link tested against the bore's ring.
constexpr int kRingSamples = 8;

void requireFinite(const Vec3& v, const std::string& what, size_t i) {
  if (!v.allFinite()) throw std::invalid_argument(what + "[" + std::to_string(i) + "]: must be finite");
}

struct Bore {
  Vec3 centre = Vec3::Zero();
  Vec3 axis = Vec3::UnitZ();
};

Bore boreBetween(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b, double s) {
  Bore bore;
  bore.centre = (1.0 - s) * a.translation() + s * b.translation();
  Vec3 za = a.linear().col(2), zb = b.linear().col(2);
  // The bore's axis has no direction of its own: turn the shorter way.
  if (za.dot(zb) < 0.0) zb = -zb;
  bore.axis = (1.0 - s) * za + s * zb;
  bore.axis = bore.axis.norm() > 1e-12 ? Vec3(bore.axis.normalized()) : za;
  return bore;
}

class Rope {
 public:
  Rope(std::vector<Vec3> points, const std::vector<RopeBox>& boxes, const RopeOptions& options)
      : x_(std::move(points)), boxes_(boxes), o_(options) {
    const size_t n = x_.size();
    double total = 0.0;
    for (size_t k = 1; k < n; ++k) total += (x_[k] - x_[k - 1]).norm();
    link_ = total / static_cast<double>(n - 1);
    v_.assign(n, Vec3::Zero());
    p_ = x_;
    mass_.assign(n, o_.linear_density * link_);
    depth_.assign(n, 0.0);
    normal_.assign(n, Vec3::UnitZ());
  }

  // The slider's weight shared by the two ends of the link it grips: the
  // link nearest the bore's centre.
  void clamp(const Bore& bore) {
    if (clamped_ >= 0) return;
    double nearest = 1e300;
    for (size_t k = 0; k + 1 < x_.size(); ++k) {
      const Vec3 d = x_[k + 1] - x_[k];
      const double t = d.squaredNorm() > 1e-15 ? std::clamp((bore.centre - x_[k]).dot(d) / d.squaredNorm(), 0.0, 1.0)
                                               : 0.0;
      const double distance = (x_[k] + t * d - bore.centre).norm();
      if (distance < nearest) nearest = distance, clamped_ = static_cast<int>(k);
    }
    mass_[clamped_] += 0.5 * o_.slider_mass;
    mass_[clamped_ + 1] += 0.5 * o_.slider_mass;
  }

  void unclamp() {
    if (clamped_ < 0) return;
    mass_[clamped_] -= 0.5 * o_.slider_mass;
    mass_[clamped_ + 1] -= 0.5 * o_.slider_mass;
    clamped_ = -1;
  }

  // One position step of length h: T moved to `tail`, the bore (if any) at `bore`.
  void step(double h, const Vec3& tail, const Bore* bore) {
    const size_t n = x_.size();
    const double keep = std::max(0.0, 1.0 - o_.damping * h);
    for (size_t j = 1; j + 1 < n; ++j) {
      v_[j] = keep * (v_[j] + h * kGravity);
      p_[j] = x_[j] + h * v_[j];
      depth_[j] = 0.0;
    }
    p_.front() = tail;
    p_.back() = x_.back();
    for (int it = 0; it < o_.iterations; ++it) {
      // Lengths last: a link stretched by the ring or a box shows in the
      // cable's shape at once, a contact left a fraction of a millimetre
      // deep is pushed out in the next step.
      if (bore != nullptr) throughBore(*bore);
      for (size_t j = 1; j + 1 < n; ++j) outOfBoxes(j);
      keepLengths();
    }
    for (size_t j = 1; j + 1 < n; ++j) {
      if (depth_[j] > 0.0) holdByFriction(j);
      v_[j] = (p_[j] - x_[j]) / h;
    }
    x_ = p_;
  }

  const std::vector<Vec3>& points() const { return x_; }

  int clampedLink() const { return clamped_; }


 private:
  double inverseMass(size_t j) const { return j == 0 || j + 1 == x_.size() ? 0.0 : 1.0 / mass_[j]; }

  // Every link back to its length at once: one Newton step on the chain's
  // length constraints, whose system is tridiagonal (a link shares a point
  // with each neighbour only). Gauss-Seidel sweeps instead left a hanging
  // chain 0.8 % too long at two sweeps per step.
  void keepLengths() {
    const size_t m = p_.size() - 1;
    direction_.resize(m);
    error_.resize(m);
    for (size_t j = 0; j < m; ++j) {
      const Vec3 d = p_[j + 1] - p_[j];
      const double len = d.norm();
      direction_[j] = len > 1e-12 ? Vec3(d / len) : Vec3::UnitZ();
      error_[j] = len - link_;
    }
    // Thomas algorithm on A lambda = -C: A_jj = w_j + w_j+1,
    // A_j,j+1 = A_j+1,j = -w_j+1 (n_j . n_j+1).
    upper_.resize(m);
    lambda_.resize(m);
    for (size_t j = 0; j < m; ++j) {
      const double diagonal = inverseMass(j) + inverseMass(j + 1);
      const double lower = j > 0 ? -inverseMass(j) * direction_[j].dot(direction_[j - 1]) : 0.0;
      const double pivot = diagonal - (j > 0 ? lower * upper_[j - 1] : 0.0);
      if (std::abs(pivot) < 1e-15) return;  // two fixed points joined by a link: nothing to move
      upper_[j] = j + 1 < m ? -inverseMass(j + 1) * direction_[j].dot(direction_[j + 1]) / pivot : 0.0;
      lambda_[j] = (-error_[j] - (j > 0 ? lower * lambda_[j - 1] : 0.0)) / pivot;
    }
    for (size_t j = m - 1; j-- > 0;) lambda_[j] -= upper_[j] * lambda_[j + 1];
    for (size_t j = 1; j < m; ++j) {
      p_[j] += inverseMass(j) * (lambda_[j - 1] * direction_[j - 1] - lambda_[j] * direction_[j]);
    }
  }

  // The point a fraction t along link k moved by -e, shared by its ends as
  // their masses and the point's place between them say.
  void movePoint(size_t k, double t, const Vec3& e) {
    const double wa = inverseMass(k) * (1.0 - t), wb = inverseMass(k + 1) * t;
    const double denominator = (1.0 - t) * wa + t * wb;
    if (denominator <= 1e-15) return;
    p_[k] -= wa / denominator * e;
    p_[k + 1] -= wb / denominator * e;
  }

  // The bore is a ring (a torus about its axis) that no stretch of the
  // cable passes through: the cable stays threaded however it bends in it,
  // as the replay's eyelet of rods keeps it. Each link is tested at a few
  // points along it, since a link is almost as long as the hole is wide.
  void throughBore(const Bore& bore) {
    const double ring = o_.bore_clearance + o_.radius + o_.ring_tube;  // the rods' centre line
    const double reach = o_.ring_tube + o_.radius;                   // nearest the cable's centre may come
    for (size_t k = 0; k + 1 < p_.size(); ++k) {
      // A link whose middle is further from the ring than half its length
      // beyond the rods' reach cannot touch them.
      const double half = 0.5 * (p_[k + 1] - p_[k]).norm();
      if ((0.5 * (p_[k] + p_[k + 1]) - bore.centre).norm() > ring + reach + half) continue;
      double deepest = 0.0, at = 0.0;
      Vec3 push = Vec3::Zero();
      for (int sample = 0; sample <= kRingSamples; ++sample) {
        const double t = static_cast<double>(sample) / kRingSamples;
        const Vec3 offset = (1.0 - t) * p_[k] + t * p_[k + 1] - bore.centre;
        const double along = offset.dot(bore.axis);
        const Vec3 radial = offset - along * bore.axis;
        const double r = radial.norm();
        if (r < 1e-12) continue;  // on the axis: the ring's full radius away
        const Vec3 from_rod = offset - ring / r * radial;
        const double distance = from_rod.norm();
        if (distance < reach && reach - distance > deepest && distance > 1e-12) {
          deepest = reach - distance, at = t, push = -(reach - distance) / distance * from_rod;
        }
      }
      if (deepest > 0.0) movePoint(k, at, push);
    }
  }

  // How far point j is inside `box` grown by the cable's radius (negative:
  // outside by that much), and the way out.
  double penetration(size_t j, const RopeBox& box, double gap, Vec3* out) const {
    const Vec3 local = box.pose.linear().transpose() * (p_[j] - box.pose.translation());
    double least = 1e300;
    int axis = 0;
    for (int a = 0; a < 3; ++a) {
      const double inside = box.half[a] + o_.radius + gap - std::abs(local[a]);
      if (inside < least) least = inside, axis = a;
    }
    if (least <= 0.0) {
      // Outside: the distance to the grown box's surface, by the parts of
      // the point beyond each face.
      Vec3 beyond = Vec3::Zero();
      for (int a = 0; a < 3; ++a) beyond[a] = std::max(std::abs(local[a]) - box.half[a] - o_.radius - gap, 0.0);
      return -beyond.norm();
    }
    if (out != nullptr) {
      Vec3 moved = local;
      moved[axis] = std::copysign(box.half[axis] + o_.radius + gap, local[axis] == 0.0 ? 1.0 : local[axis]);
      *out = box.pose * moved;
    }
    return least;
  }

  void outOfBoxes(size_t j) {
    for (size_t b = 0; b < boxes_.size(); ++b) {
      Vec3 out;
      const double inside = penetration(j, boxes_[b], b == 0 ? o_.table_gap : 0.0, &out);
      if (inside <= 0.0) continue;
      normal_[j] = (out - p_[j]) / inside;
      depth_[j] += inside;
      p_[j] = out;
    }
  }

  void holdByFriction(size_t j) {
    const Vec3 moved = p_[j] - x_[j];
    const Vec3 tangential = moved - moved.dot(normal_[j]) * normal_[j];
    const double slide = tangential.norm(), hold = o_.friction * depth_[j];
    p_[j] -= slide <= hold ? tangential : Vec3(hold / slide * tangential);
  }

  std::vector<Vec3> x_, p_, v_;
  std::vector<double> mass_, depth_;
  std::vector<Vec3> direction_;
  std::vector<double> error_, upper_, lambda_;  // scratch of keepLengths
  std::vector<Vec3> normal_;
  std::vector<RopeBox> boxes_;
  RopeOptions o_;
  double link_ = 0.0;
  int clamped_ = -1;
};

void validate(const std::vector<Vec3>& layout, double segment, const RopeMotion& motion,
              const std::vector<RopeBox>& boxes, const RopeOptions& o) {
  const size_t n = motion.tails.size();
  if (motion.sliders.size() != n || motion.slider_modes.size() != n) {
    throw std::invalid_argument("tails, sliders, slider_modes: expected one of each per state, got " +
                                std::to_string(n) + ", " + std::to_string(motion.sliders.size()) + ", " +
                                std::to_string(motion.slider_modes.size()));
  }
  if (n == 0) throw std::invalid_argument("tails: at least one state");
  if (layout.size() < 2) throw std::invalid_argument("layout: at least T and F");
  for (size_t k = 0; k < layout.size(); ++k) requireFinite(layout[k], "layout", k);
  for (size_t i = 0; i < n; ++i) {
    requireFinite(motion.tails[i], "tails", i);
    if (!motion.sliders[i].matrix().allFinite()) {
      throw std::invalid_argument("sliders[" + std::to_string(i) + "]: must be finite");
    }
  }
  if (boxes.empty()) throw std::invalid_argument("boxes: at least the table");
  for (size_t b = 0; b < boxes.size(); ++b) {
    if (!boxes[b].pose.matrix().allFinite() || !(boxes[b].half.array() >= 0.0).all()) {
      throw std::invalid_argument("boxes[" + std::to_string(b) + "]: a finite pose and non-negative half extents");
    }
  }
  if (!(segment > 0.0) || !std::isfinite(segment)) throw std::invalid_argument("segment: must be positive");
  const bool positive = o.state_seconds > 0.0 && o.linear_density > 0.0 && o.radius >= 0.0 &&
                        o.slider_mass >= 0.0 && o.friction >= 0.0 && o.bore_clearance > 0.0 &&
                        o.damping >= 0.0 && o.settle_seconds >= 0.0;
  if (!positive || o.substeps < 1 || o.iterations < 1) {
    throw std::invalid_argument("rope options: positive durations, masses, clearance; at least one substep and "
                                "iteration");
  }
}

}  // namespace

RopeResult carryRope(const std::vector<Vec3>& layout, double segment, const RopeMotion& motion,
                     const std::vector<RopeBox>& boxes, const RopeOptions& options) {
  validate(layout, segment, motion, boxes, options);
  double total = 0.0;
  for (size_t k = 1; k < layout.size(); ++k) total += (layout[k] - layout[k - 1]).norm();
  const int links = std::max(1, static_cast<int>(std::ceil(total / segment - 1e-9)));
  Rope rope(evenlySpaced(layout, links + 1), boxes, options);
  const double h = options.state_seconds / options.substeps;
  RopeResult out;
  const size_t n = motion.tails.size();
  out.points.reserve(n);
  out.clamped_link.reserve(n);
  const auto boreAt = [&](size_t i) { return boreBetween(motion.sliders[i], motion.sliders[i], 0.0); };
  {
    const Bore bore = boreAt(0);
    const bool held = motion.slider_modes[0] == RopeSlider::kBore;
    const int settle = static_cast<int>(std::round(options.settle_seconds / h));
    for (int k = 0; k < settle; ++k) rope.step(h, motion.tails[0], held ? &bore : nullptr);
    out.points.push_back(rope.points());
    out.clamped_link.push_back(rope.clampedLink());
  }
  for (size_t i = 1; i < n; ++i) {
    const RopeSlider before = motion.slider_modes[i - 1], after = motion.slider_modes[i];
    // As the replay does: a slider let go before the motion that no longer
    // holds it, taken after the motion that arrives where it is held.
    if (before == RopeSlider::kBore && after == RopeSlider::kClamped) rope.clamp(boreAt(i - 1));
    const bool through = before == RopeSlider::kBore && after == RopeSlider::kBore;
    for (int k = 1; k <= options.substeps; ++k) {
      const double s = static_cast<double>(k) / options.substeps;
      const Vec3 tail = (1.0 - s) * motion.tails[i - 1] + s * motion.tails[i];
      const Bore bore = boreBetween(motion.sliders[i - 1], motion.sliders[i], s);
      rope.step(h, tail, through ? &bore : nullptr);
    }
    if (before == RopeSlider::kClamped && after != RopeSlider::kClamped) rope.unclamp();
    out.points.push_back(rope.points());
    out.clamped_link.push_back(rope.clampedLink());
  }
  return out;
}

}  // namespace tetherplan
