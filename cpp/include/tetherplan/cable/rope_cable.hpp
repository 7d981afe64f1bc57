// The fixed-end cable as a rope of point masses carried through a whole
// motion (SPEC §6.4, slack_model "rope"): what lies on the table stays
// there by Coulomb friction until the pull on it exceeds what friction
// holds; what is lifted hangs from the slider's bore under gravity (a
// catenary, as a chain of equal links settles into). The shape depends on
// the motion so far, so a whole path is carried in one call.
//
// The rule, per state: the motion from the previous state is split into
// substeps over the state's duration; T and the bore move linearly across
// them (the bore by position, its axis by normalised interpolation). Each
// substep is a position-based step: gravity and velocity damping predict
// the free points, then the links' lengths, the bore and the boxes are
// enforced by Gauss-Seidel projection, and a point resting on a box is
// held where it was while the tangential displacement stays within
// friction's share of its pressing depth (Coulomb's static limit in
// position form: mu * g * h^2 per substep for a point pressed by its own
// weight), and slides by the excess beyond it. Velocities are the
// positions' differences, so the cable carries its motion from step to
// step as a light chain does. The bore is a frictionless ring of rods (a
// torus about its axis) no stretch of the cable passes through, so the
// cable stays threaded however it bends in it; a slider let go is a weight
// clamped on the link the bore last held. F and T are fixed points of the
// cable.
#pragma once

#include <vector>

#include <Eigen/Geometry>

namespace tetherplan {

enum class RopeSlider : int {
  kNone = 0,     // no slider on the cable
  kBore = 1,     // held, or resting in its holder: the cable runs through the bore at the pose
  kClamped = 2,  // let go: its weight clamped on the cable where the bore was
};

struct RopeBox {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();  // the box's centre, world
  Eigen::Vector3d half = Eigen::Vector3d::Zero();          // half extents
};

struct RopeOptions {
  double state_seconds = 0.05;   // the motion from one state to the next
  int substeps = 24;             // position steps per state
  int iterations = 2;            // projection sweeps per substep
  double settle_seconds = 1.0;   // at the first state before the motion
  double linear_density = 0.08;  // kg/m
  double slider_mass = 0.05;     // kg, clamped on the cable when let go
  double radius = 0.004;         // m, the cable's
  double friction = 0.25;        // Coulomb coefficient between the cable and a box (the table)
  double bore_clearance = 0.011; // m between the cable and the bore's ring, the cable centred in it
  double ring_tube = 0.008;      // m, the radius of the ring's rods
  // m the cable lying on the table (the first box) keeps above it: the
  // height the planner's scene takes for a cable resting on it, clear.
  double table_gap = 0.001;
  double damping = 2.0;          // 1/s, velocity decay of the free points
};

struct RopeMotion {
  std::vector<Eigen::Vector3d> tails;          // T per state
  std::vector<Eigen::Isometry3d> sliders;      // the slider's pose per state (z: the bore's axis)
  std::vector<RopeSlider> slider_modes;        // per state
};

struct RopeResult {
  std::vector<std::vector<Eigen::Vector3d>> points;  // per state, the cable's points from T to F
  std::vector<int> clamped_link;                     // per state, the link a let-go slider grips (-1: none)
};

// The cable laid out as `layout` (a polyline from T to F, its length the
// cable's) carried through `motion`: its points every `segment` of length
// (the layout resampled evenly), per state, and the link a let-go slider
// grips. `boxes[0]` is the table, whose friction holds the lying cable
// (with `table_gap`); the others are obstacles it rests on. Throws std::invalid_argument for arrays of different
// lengths, non-finite input or options out of range.
RopeResult carryRope(const std::vector<Eigen::Vector3d>& layout, double segment, const RopeMotion& motion,
                     const std::vector<RopeBox>& boxes, const RopeOptions& options);

}  // namespace tetherplan
