// Outcomes a caller acts on, by name: a planning query's status (beside the
// reason written for a person) and a CMMS candidate's verdict.
#pragma once

namespace tetherplan {

// How a planning query (planArm, planTimedBridge) ended.
enum class PlanStatus : int {
  Ok = 0,
  StartOutOfLimits = 1,  // planArm: the start is outside the planning limits
  GoalOutOfLimits = 2,
  StartInCollision = 3,  // planArm: the start collides (the reason names the pairs)
  GoalInCollision = 4,
  InvalidStart = 5,      // timed bridge: the start fails at the gap's first state (limits, bend, cable, collision)
  InvalidGoal = 6,       // timed bridge: the goal fails at the gap's last state
  NoPath = 7,            // the search used its time (or node budget) without finding a path
};

// A slider candidate's verdict at one state, ordered by how far the
// candidate got (kept last among the checks it passed).
enum class CandidateVerdict : int {
  Kept = 0,
  NoIk = 1,              // no grasp variant has an IK solution within the limits
  ArmCollides = 2,       // every reachable grasp collides (arm, slider, tool, environment)
  CableCollides = 3,     // the arm fits but a cable segment T-S-anchor hits something
  AccOverThreshold = 4,  // kept by the core, but A_cc through the slider exceeds the threshold (set by the caller)
  CableTooShort = 5,     // fixed end: T -> S -> F is longer than the cable
  FoldsAtSlider = 6,     // within a fold bound: no placement, even turned towards the anchor, keeps to it
  HangsOnArm = 7,        // fixed end: the slack beyond S, hanging, meets the links it must hang clear of
};

const char* statusName(PlanStatus status);
const char* verdictName(CandidateVerdict verdict);

}  // namespace tetherplan
