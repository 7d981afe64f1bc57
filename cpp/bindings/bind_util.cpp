// Outcomes Python reads by name: the planning status and the CMMS verdict.
#include "bindings.hpp"
#include "tetherplan/util/status.hpp"

namespace tetherplan::bindings {

void bindUtil(py::module_& m) {
  py::enum_<PlanStatus>(m, "PlanStatus", "How a planning query (plan_arm, timed_bridge) ended.")
      .value("ok", PlanStatus::Ok)
      .value("start_out_of_limits", PlanStatus::StartOutOfLimits)
      .value("goal_out_of_limits", PlanStatus::GoalOutOfLimits)
      .value("start_in_collision", PlanStatus::StartInCollision)
      .value("goal_in_collision", PlanStatus::GoalInCollision)
      .value("invalid_start", PlanStatus::InvalidStart)
      .value("invalid_goal", PlanStatus::InvalidGoal)
      .value("no_path", PlanStatus::NoPath);
  py::enum_<CandidateVerdict>(m, "Verdict",
                              "A CMMS slider candidate's verdict at one state; verdict arrays hold int(Verdict.x).")
      .value("kept", CandidateVerdict::Kept)
      .value("no_ik", CandidateVerdict::NoIk)
      .value("arm_collides", CandidateVerdict::ArmCollides)
      .value("cable_collides", CandidateVerdict::CableCollides)
      .value("acc_over_threshold", CandidateVerdict::AccOverThreshold)
      .value("cable_too_short", CandidateVerdict::CableTooShort)
      .value("folds_at_slider", CandidateVerdict::FoldsAtSlider)
      .value("hangs_on_arm", CandidateVerdict::HangsOnArm);
}

}  // namespace tetherplan::bindings
