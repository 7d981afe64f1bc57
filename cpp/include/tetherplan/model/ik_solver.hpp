// Inverse kinematics for one arm chain: damped least squares
// (Levenberg-Marquardt) inside the planning limits, with random restarts.
#pragma once

#include <cstdint>

#include <Eigen/Geometry>

#include "tetherplan/model/kinematics.hpp"

namespace tetherplan {

struct IkOptions {
  // Attempts in all: the first starts from the seed (if one is given), the
  // others from uniform random configurations inside the planning limits.
  int max_attempts = 100;
  int max_iterations = 40;  // per attempt (stalled descents stop earlier)
  double position_tolerance = 1e-5;
  double rotation_tolerance = 1e-4;
  // When the attempt from the seed fails, this many solutions from random
  // restarts are collected and the one nearest the seed is returned.
  int solutions_to_compare = 4;
  // Wall-clock cap in seconds (0 = none). Only a cap: results stay
  // deterministic unless it is actually hit.
  double time_limit = 0.0;
};

struct IkResult {
  bool success = false;
  ArmVector q;
  int attempts = 0;
  int iterations = 0;
  double position_error = 0.0;
  double rotation_error = 0.0;
};

// `seed` may be null. Deterministic for a given (target, seed, rng_seed).
IkResult solveIk(const ArmChain& arm, const Eigen::Isometry3d& target, const double* seed,
                 uint64_t rng_seed, const IkOptions& options);

// KDL's ChainIkSolverPos_NR_JL with the same restart budget, as a reference
// point for benchmarks and tests; not used by the planners.
IkResult solveIkKdlNrJl(const ArmChain& arm, const Eigen::Isometry3d& target, const double* seed,
                        uint64_t rng_seed, const IkOptions& options);

}  // namespace tetherplan
