#include "tetherplan/model/ik_solver.hpp"

#include <chrono>
#include <cmath>

#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl/chainiksolverpos_nr_jl.hpp>
#include <kdl/chainiksolvervel_pinv.hpp>

#include "tetherplan/util/rng.hpp"

namespace tetherplan {
namespace {

using ArmMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxArmDof, kMaxArmDof>;
using Clock = std::chrono::steady_clock;

constexpr int kStallWindow = 10;
constexpr double kStallRatio = 0.1;

void keepInLimits(const ArmChain& arm, ArmVector& q) {
  for (int j = 0; j < arm.dof(); ++j) {
    if (arm.continuous()[j]) {
      q[j] = std::remainder(q[j], 2.0 * M_PI);  // a continuous joint wraps, it has no stop
    } else {
      q[j] = std::min(std::max(q[j], arm.lower()[j]), arm.upper()[j]);
    }
  }
}

void randomConfiguration(const ArmChain& arm, Rng& rng, ArmVector& q) {
  q.resize(arm.dof());
  for (int j = 0; j < arm.dof(); ++j) q[j] = rng.uniform(arm.lower()[j], arm.upper()[j]);
}

bool converged(const Eigen::Matrix<double, 6, 1>& err, const IkOptions& options) {
  return err.head<3>().norm() <= options.position_tolerance &&
         err.tail<3>().norm() <= options.rotation_tolerance;
}

ArmVector dampedStep(const ArmJacobian& jac, const Eigen::Matrix<double, 6, 1>& err,
                     double lambda) {
  const ArmMatrix normal = jac.transpose() * jac;
  ArmMatrix damped = normal;
  // Marquardt's scaling plus a floor keeps the step defined at singular
  // configurations and for frozen (zeroed) columns.
  for (int j = 0; j < jac.cols(); ++j) damped(j, j) += lambda * (normal(j, j) + 1e-6);
  return damped.ldlt().solve(jac.transpose() * err);
}

// One Levenberg-Marquardt descent from q (modified in place). Returns whether
// it reached the tolerances; `iterations` accumulates the steps taken.
bool descend(const ArmChain& arm, const Eigen::Isometry3d& target, const IkOptions& options,
             ArmVector& q, int& iterations, Eigen::Matrix<double, 6, 1>& err) {
  const int n = arm.dof();
  keepInLimits(arm, q);
  Eigen::Isometry3d tip;
  ArmJacobian jac;
  arm.fkWithJacobian(q.data(), tip, jac);
  err = poseError(tip, target);
  double cost = err.squaredNorm();
  double lambda = 1e-3;
  ArmVector candidate(n);
  ArmJacobian candidate_jac;
  double checkpoint_cost = cost;
  for (int it = 0; it < options.max_iterations; ++it) {
    if (converged(err, options)) return true;
    // A descent heading for a solution shrinks the error by orders of
    // magnitude within a few steps; one that has not is in a local minimum or
    // pinned at a limit, and a fresh restart is the cheaper bet.
    if (it > 0 && it % kStallWindow == 0) {
      if (cost > kStallRatio * checkpoint_cost) break;
      checkpoint_cost = cost;
    }
    ++iterations;
    ArmVector step = dampedStep(jac, err, lambda);
    // Joints resting on a limit that the step would push further out are
    // frozen and the step re-solved without them, so that the others still
    // make full progress instead of being dragged by a clamped joint.
    bool frozen = false;
    ArmJacobian free_jac = jac;
    for (int j = 0; j < n; ++j) {
      const bool at_lower = q[j] <= arm.lower()[j] + 1e-12 && step[j] < 0.0;
      const bool at_upper = q[j] >= arm.upper()[j] - 1e-12 && step[j] > 0.0;
      if (at_lower || at_upper) {
        free_jac.col(j).setZero();
        frozen = true;
      }
    }
    if (frozen) step = dampedStep(free_jac, err, lambda);
    const double largest = step.cwiseAbs().maxCoeff();
    if (largest > 0.5) step *= 0.5 / largest;  // keep each step in the linear regime
    candidate = q + step;
    keepInLimits(arm, candidate);
    Eigen::Isometry3d candidate_tip;
    arm.fkWithJacobian(candidate.data(), candidate_tip, candidate_jac);
    const Eigen::Matrix<double, 6, 1> candidate_err = poseError(candidate_tip, target);
    const double candidate_cost = candidate_err.squaredNorm();
    if (candidate_cost < cost) {
      q = candidate;
      jac = candidate_jac;
      err = candidate_err;
      cost = candidate_cost;
      lambda = std::max(lambda * 0.1, 1e-9);
    } else {
      lambda *= 8.0;
      // Pinned against a limit or in a local minimum: a restart is cheaper.
      if (lambda > 1e4) break;
    }
  }
  return converged(err, options);
}

template <typename Attempt>
IkResult restartLoop(const ArmChain& arm, const double* seed, uint64_t rng_seed,
                     const IkOptions& options, Attempt&& attempt) {
  const int n = arm.dof();
  Rng rng(rng_seed);
  IkResult best;
  best.q = ArmVector::Zero(n);
  best.position_error = best.rotation_error = NAN;
  double best_distance = INFINITY;
  // Distances are measured to the seed as clamped into the limits: a wild
  // seed (1e200) would otherwise make every distance inf and lose solutions.
  ArmVector seed_in_limits(n);
  if (seed != nullptr) {
    seed_in_limits = Eigen::Map<const Eigen::VectorXd>(seed, n);
    keepInLimits(arm, seed_in_limits);
  }
  int solutions = 0;
  const auto started = Clock::now();
  ArmVector q(n);
  for (int a = 0; a < options.max_attempts; ++a) {
    if (a == 0 && seed != nullptr) {
      q = seed_in_limits;
    } else {
      randomConfiguration(arm, rng, q);
    }
    ++best.attempts;
    Eigen::Matrix<double, 6, 1> err;
    if (attempt(q, best.iterations, err)) {
      const double distance = seed == nullptr ? 0.0 : (q - seed_in_limits).norm();
      if (distance < best_distance) {
        best_distance = distance;
        best.success = true;
        best.q = q;
        best.position_error = err.head<3>().norm();
        best.rotation_error = err.tail<3>().norm();
      }
      ++solutions;
      if (seed == nullptr || a == 0 || solutions >= options.solutions_to_compare) break;
    }
    if (options.time_limit > 0.0 &&
        std::chrono::duration<double>(Clock::now() - started).count() > options.time_limit) {
      break;
    }
  }
  return best;
}

}  // namespace

IkResult solveIk(const ArmChain& arm, const Eigen::Isometry3d& target, const double* seed,
                 uint64_t rng_seed, const IkOptions& options) {
  if (!arm.mightReach(target.translation(), options.position_tolerance)) {
    IkResult out;
    out.q = ArmVector::Zero(arm.dof());
    out.position_error = out.rotation_error = NAN;
    return out;
  }
  return restartLoop(arm, seed, rng_seed, options,
                     [&](ArmVector& q, int& iterations, Eigen::Matrix<double, 6, 1>& err) {
                       return descend(arm, target, options, q, iterations, err);
                     });
}

IkResult solveIkKdlNrJl(const ArmChain& arm, const Eigen::Isometry3d& target, const double* seed,
                        uint64_t rng_seed, const IkOptions& options) {
  // KDL works in the chain's base frame.
  const KDL::Chain& chain = arm.kdlChain();
  const Eigen::Isometry3d local = arm.basePose().inverse() * target;
  KDL::Frame goal;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) goal.M(r, c) = local.linear()(r, c);
    goal.p(r) = local.translation()(r);
  }
  const int n = arm.dof();
  KDL::JntArray lo(n), hi(n), q_init(n), q_out(n);
  for (int j = 0; j < n; ++j) {
    lo(j) = arm.lower()[j];
    hi(j) = arm.upper()[j];
  }
  KDL::ChainFkSolverPos_recursive fk(chain);
  KDL::ChainIkSolverVel_pinv vel(chain);
  // KDL's NR_JL stops on a twist-norm eps; the tighter of our two tolerances
  // is used and the result re-checked against both below.
  KDL::ChainIkSolverPos_NR_JL solver(chain, lo, hi, fk, vel, options.max_iterations,
                                     std::min(options.position_tolerance,
                                              options.rotation_tolerance));
  return restartLoop(arm, seed, rng_seed, options,
                     [&](ArmVector& q, int& iterations, Eigen::Matrix<double, 6, 1>& err) {
                       for (int j = 0; j < n; ++j) q_init(j) = q[j];
                       solver.CartToJnt(q_init, goal, q_out);
                       iterations += options.max_iterations;
                       for (int j = 0; j < n; ++j) q[j] = q_out(j);
                       err = poseError(arm.fk(q.data()), target);
                       return converged(err, options) && arm.withinLimits(q.data(), 1e-12);
                     });
}

}  // namespace tetherplan
