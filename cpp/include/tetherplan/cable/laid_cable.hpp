// The fixed-end cable beyond the slider as it lies along a motion (SPEC
// §6.4, slack_model "laid"): the part resting on the table stays where it
// was laid, friction holding it; the part lifted off it hangs from the
// slider as a catenary that touches down on the table with no slope. The
// shape depends on the motion so far, not on the state alone, so a whole
// path is laid in one call, state after state.
//
// The quasi-static rule, per state:
// - The cable leaves the slider along its bore, away from T, for
//   `exit_length` before it hangs (a cable does not turn at a point).
// - The length beyond S is the cable's length less T -> S. T -> S is
//   straight where the slider moves away from T; where T comes nearer, the
//   cable does not slide back through the bore at once: T -> S keeps up to
//   `tail_slack` of its earlier length.
// - Where the hanging catenary with its vertex at the touch-down point needs
//   more cable than is lifted, the cable peels off the table along where it
//   lies, the touch-down point moving towards F, until it has enough.
// - Where more cable is lifted than the catenary needs, the extra is laid
//   down straight towards the slider's foot, as a cable lowered onto a table
//   falls where it hangs.
// - Peeled up to F (the whole cable lifted), it hangs from S to F with its
//   length kept.
#pragma once

#include <vector>

#include <Eigen/Core>

namespace tetherplan {

struct LaidCableOptions {
  double floor_z = -1e9;      // the height of a cable lying on the table (its centre)
  double exit_length = 0.03;  // m along the bore beyond S before the cable hangs
  double tail_slack = 0.03;   // m T -> S may keep beyond straight when T comes nearer
  int points = 60;            // S -> F, both ends included: the same count for every state
};

// Points of the cable T -> S -> F for each state i: T = tails[i], the slider
// at sliders[i] with its bore along exits[i] (a unit vector away from T),
// `length` of cable in all. `lying` is where the cable lies at the first
// state, from its touch-down point to F (the floor height is taken from
// `options`; F is its last point). Every polyline has 1 + options.points
// points: T, then S -> F evenly spaced by arc length (S first). Throws
// std::invalid_argument for arrays of different lengths, a non-finite
// input, or a cable too short for T -> S at some state.
std::vector<std::vector<Eigen::Vector3d>> layCable(const std::vector<Eigen::Vector3d>& tails,
                                                   const std::vector<Eigen::Vector3d>& sliders,
                                                   const std::vector<Eigen::Vector3d>& exits,
                                                   const std::vector<Eigen::Vector3d>& lying, double length,
                                                   const LaidCableOptions& options);

// The length of cable hanging from height h above the floor that touches
// down with no slope d away horizontally: the catenary with its vertex at
// the touch-down point.
double touchdownLength(double h, double d);

}  // namespace tetherplan
