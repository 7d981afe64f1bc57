// Conservative volumes of a shape: capsules
// and boxes that contain it (outer) and that it contains (inner), posed with
// their body, and the closed-form test that decides a pair from them alone
// wherever they are not within a hair of each other. What they leave open
// goes to FCL, so the answer is the exact shapes' answer: outer volumes
// apart means the shapes are apart; inner volumes meeting means they meet.
#pragma once

#include <Eigen/Geometry>

#include "tetherplan/collision/shape.hpp"

namespace tetherplan {

// A capsule (segment a-b, radius; a sphere when a == b) or an oriented box
// (centre a, axes the columns of `axes`, half sizes `half`).
struct Volume {
  enum class Kind { Capsule, Box };
  Kind kind = Kind::Capsule;
  Eigen::Vector3d a = Eigen::Vector3d::Zero(), b = Eigen::Vector3d::Zero();
  double radius = 0.0;
  Eigen::Matrix3d axes = Eigen::Matrix3d::Identity();
  Eigen::Vector3d half = Eigen::Vector3d::Zero();
  bool aligned = true;  // a box whose axes are its shape frame's: posed, they are the pose's rotation

  static Volume capsule(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double radius);
  static Volume box(const Eigen::Vector3d& center, const Eigen::Matrix3d& axes, const Eigen::Vector3d& half);
  Volume posed(const Eigen::Isometry3d& pose) const;
  void poseInto(const Eigen::Isometry3d& pose, Volume& out) const;
};

// The distance between two volumes where they are close (exact for every
// pair of kinds), a lower bound on it where they are clearly apart; not
// positive exactly when they meet.
double separation(const Volume& x, const Volume& y);

struct Volumes {
  static constexpr int kMax = 2;
  static constexpr int kPieces = 4;
  Volume outer[kMax];
  mutable Volume inner[kMax];  // posed ones through posedInner()
  int outer_count = 0, inner_count = 0, piece_count = 0;
  // outer[0] is the shape itself (boxes, spheres, capsules): decided in closed form.
  bool exact = false;

  Volumes posed(const Eigen::Isometry3d& pose) const;
  // posed() without a copy of the whole set: `out` keeps its own storage.
  // The inner volumes and the pieces, needed only where the outer ones
  // leave a pair open, are posed on their first use: `this` and `pose`
  // must outlive that.
  void poseInto(const Eigen::Isometry3d& pose, Volumes& out) const;
  const Volume* posedInner() const;

  // Meshes and hulls: capsules whose union holds the shape (each around the
  // part of it between two parallel planes), far tighter together than any
  // one volume around a bent link. Posed ones through posedPieces().
  const Volume* posedPieces() const;
  void setPieces(const Volume* pieces, int count);

 private:
  void poseRest() const;
  mutable Volume pieces_[kPieces];
  mutable bool rest_posed_ = true;       // inner volumes and pieces
  const Volumes* source_ = nullptr;      // their unposed originals, until posed
  const Eigen::Isometry3d* pose_ = nullptr;
};

// The volumes of `shape` in its own frame. Cylinders: the capsule and the
// box around them, the capsule and the box inside. Meshes and convex hulls:
// a capsule around the vertices (along their longest spread) and the
// smaller of their box in the shape frame and along their principal axes;
// pieces: four slabs across the shape along the axis that makes them
// smallest, each slab's part of the shape in its smallest capsule (along
// the frame's or its own principal axes);
// inside a convex hull given as a closed convex surface, a capsule along
// each of its two longest spreads; inside a
// mesh nothing (it is a surface: a body within it is no contact).
Volumes shapeVolumes(const Shape& shape);

enum class PairVerdict { Apart, Touching, Undecided };

// Apart when some outer volumes are further apart than a hair, or every
// piece of one shape is (from some outer volume of the other, or from all
// of its pieces); Touching when inner volumes (or the shapes themselves,
// when exact) overlap by more; otherwise Undecided, for the exact narrow
// phase.
PairVerdict decidePair(const Volumes& a, const Volumes& b);

// decidePair's verdict, and a lower bound on the shapes' distance where it
// is Apart: the first separation of their outer volumes of at least
// `enough`, else the largest, else what their pieces show (0 for the other
// verdicts).
double clearanceBound(const Volumes& a, const Volumes& b, double enough, PairVerdict& verdict);

}  // namespace tetherplan
