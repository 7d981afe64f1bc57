#include "tetherplan/util/status.hpp"

namespace tetherplan {

const char* statusName(PlanStatus status) {
  switch (status) {
    case PlanStatus::Ok: return "ok";
    case PlanStatus::StartOutOfLimits: return "start_out_of_limits";
    case PlanStatus::GoalOutOfLimits: return "goal_out_of_limits";
    case PlanStatus::StartInCollision: return "start_in_collision";
    case PlanStatus::GoalInCollision: return "goal_in_collision";
    case PlanStatus::InvalidStart: return "invalid_start";
    case PlanStatus::InvalidGoal: return "invalid_goal";
    case PlanStatus::NoPath: return "no_path";
  }
  return "unknown";
}

const char* verdictName(CandidateVerdict verdict) {
  switch (verdict) {
    case CandidateVerdict::Kept: return "kept";
    case CandidateVerdict::NoIk: return "no_ik";
    case CandidateVerdict::ArmCollides: return "arm_collides";
    case CandidateVerdict::CableCollides: return "cable_collides";
    case CandidateVerdict::AccOverThreshold: return "acc_over_threshold";
    case CandidateVerdict::CableTooShort: return "cable_too_short";
    case CandidateVerdict::FoldsAtSlider: return "folds_at_slider";
    case CandidateVerdict::HangsOnArm: return "hangs_on_arm";
  }
  return "unknown";
}

}  // namespace tetherplan
