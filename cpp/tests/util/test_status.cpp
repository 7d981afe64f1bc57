#include <gtest/gtest.h>

#include "tetherplan/util/status.hpp"

using namespace tetherplan;

TEST(Status, NamesAreThePythonNames) {
  EXPECT_STREQ(statusName(PlanStatus::Ok), "ok");
  EXPECT_STREQ(statusName(PlanStatus::InvalidStart), "invalid_start");
  EXPECT_STREQ(verdictName(CandidateVerdict::AccOverThreshold), "acc_over_threshold");
  // The candidates' verdicts are ordered by progress (sliderCandidates takes the maximum).
  EXPECT_LT(CandidateVerdict::NoIk, CandidateVerdict::ArmCollides);
  EXPECT_LT(CandidateVerdict::ArmCollides, CandidateVerdict::CableCollides);
}
