#include "tetherplan/cable/cmms_candidates.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "tetherplan/util/rng.hpp"
#include "tetherplan/util/threads.hpp"

namespace tetherplan {

Eigen::Vector3d sliderPosition(const Eigen::Isometry3d& tool_pose, const Eigen::Vector3d& tail,
                               const Eigen::Vector3d& tail_normal, double alpha_s, double z_min) {
  Eigen::Vector3d p = tool_pose * tail + tool_pose.linear() * (alpha_s * tail_normal.normalized());
  p.z() = std::max(p.z(), z_min);  // h_i: never below the slider clearance over the table
  return p;
}

namespace {

// Slider frame at p with its z axis (the cable hole) towards `towards`.
Eigen::Isometry3d sliderPose(const Eigen::Vector3d& p, const Eigen::Vector3d& towards) {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  Eigen::Vector3d dir = towards - p;
  if (dir.norm() > 1e-9) {
    pose.linear() = Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), dir.normalized()).toRotationMatrix();
  }
  pose.translation() = p;
  return pose;
}

// One state of one track: what the slider held in one variant can do there.
struct TrackState {
  CandidateVerdict verdict = CandidateVerdict::NoIk;  // kept, or how far the first placement got
  int placement = -1;
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  std::vector<Eigen::Vector3d> cable;
  Eigen::VectorXd q;
};

// The slack beyond S hanging from it (request.hang_clear_of): S and the
// catenary of the length left, touching down on the floor.
std::vector<double> hangingSlack(const SliderCandidateRequest& request, const Eigen::Vector3d& tail,
                                 const Eigen::Vector3d& slider) {
  CableShapeOptions hanging = request.cable;
  hanging.catenary = true;
  const std::vector<Eigen::Vector3d> cable = cableThroughSlider(tail, slider, request.anchor, hanging);
  return flattenPoints(std::vector<Eigen::Vector3d>(cable.begin() + 1, cable.end()));
}

// One placement at one state for one variant (S at `slider`, T at `tail`):
// IK from the track's previous solution, then the arm, the cable and (with
// a fixed end and request.hang_clear_of) the hanging slack checked, each
// only once the one before has passed.
CandidateVerdict tryPlacement(CollisionScene& scene, const ArmChain& arm, const Eigen::Isometry3d& tcp_goal,
                              const std::vector<Eigen::Vector3d>& cable, const Eigen::Vector3d& tail,
                              const Eigen::Vector3d& slider, const SliderCandidateRequest& request,
                              std::vector<double> all, int offset,
                              const std::vector<double>& previous, uint64_t stream, const IkOptions& ik,
                              SliderCandidates& out, Eigen::VectorXd& q) {
  const IkResult r = solveIk(arm, tcp_goal, previous.data(), stream, ik);
  ++out.ik_calls;
  if (!r.success) return CandidateVerdict::NoIk;
  std::copy(r.q.data(), r.q.data() + arm.dof(), all.begin() + offset);
  ++out.collision_checks;
  if (!scene.isValid(all.data(), CablePolyline{})) return CandidateVerdict::ArmCollides;
  const std::vector<double> flat = flattenPoints(cable);
  ++out.collision_checks;
  if (!scene.isValid(all.data(), CablePolyline{flat.data(), static_cast<int>(cable.size())})) {
    return CandidateVerdict::CableCollides;
  }
  if (request.cable.fixed_end && !request.hang_clear_of.empty()) {
    const std::vector<double> hang = hangingSlack(request, tail, slider);
    ++out.collision_checks;
    if (scene.polylineMeetsLinks(all.data(), CablePolyline{hang.data(), static_cast<int>(hang.size() / 3)},
                                 request.hang_radius, request.hang_clear_of)) {
      return CandidateVerdict::HangsOnArm;
    }
  }
  q = r.q;
  return CandidateVerdict::Kept;
}

// The placement order at a state: Eq. 5 first, then the placement the
// neighbour used (the motion stays smooth), then the rest.
std::vector<int> placementOrder(int placements, int neighbour_placement) {
  std::vector<int> order{0};
  if (neighbour_placement != 0) order.push_back(neighbour_placement);
  for (int k = 1; k < placements; ++k) {
    if (k != neighbour_placement) order.push_back(k);
  }
  return order;
}

// A placement's slider turned about T towards the anchor, in the plane of
// T -> S and T -> anchor, by the least angle that brings the cable's turn
// at the slider within max_fold (bisected: the turn shrinks as S swings
// towards the line T -> anchor, and is gone on it). Continuous in the tool
// pose, so a track that crosses the bound keeps moving smoothly.
Eigen::Vector3d turnedTowardsAnchor(const SliderCandidateRequest& request, size_t i, int k,
                                    const Eigen::Vector3d& tail_world) {
  const SliderPlacement& placement = request.placements[k];
  const Eigen::Vector3d d = request.tool_poses[i].linear() * placement.in_tool;
  const Eigen::Vector3d along = d.normalized(), w = request.anchor - tail_world;
  Eigen::Vector3d e = w - w.dot(along) * along;
  if (e.norm() < 1e-9) e = along.unitOrthogonal();  // S straight away from the anchor: any side will do
  e.normalize();
  const double full = std::atan2(w.dot(e), w.dot(along));
  auto at = [&](double turn) {
    Eigen::Vector3d p = tail_world + d.norm() * (std::cos(turn) * along + std::sin(turn) * e);
    p.z() = std::max(p.z() + placement.lift, request.z_min);
    return p;
  };
  auto folds = [&](double turn) {
    return foldAtSlider(cableThroughSlider(tail_world, at(turn), request.anchor, request.cable)) > request.max_fold;
  };
  double lo = 0.0, hi = full;
  for (int step = 0; step < 30; ++step) {
    const double mid = 0.5 * (lo + hi);
    (folds(mid) ? lo : hi) = mid;
  }
  return at(hi);
}

// One try at a state: placement k, as it is or turned towards the anchor,
// with its cable once made.
struct PlacementTry {
  int k;
  Eigen::Vector3d position;
  std::vector<Eigen::Vector3d> cable;
};

// The tries at a state in order: the placements as placementOrder gives
// them; with a fold bound, each that folds the cable beyond it turned
// towards the anchor in its place (left out where even that folds it, the
// slider lifted to z_min). Without a bound the positions and cables are
// made lazily (NaN and empty here), since most states keep the first
// placement tried.
std::vector<PlacementTry> placementTries(const SliderCandidateRequest& request, size_t i, int neighbour_placement,
                                         const Eigen::Vector3d& tail_world) {
  const std::vector<int> order = placementOrder(static_cast<int>(request.placements.size()), neighbour_placement);
  std::vector<PlacementTry> tries;
  for (const int k : order) {
    if (request.max_fold >= M_PI) {
      tries.push_back({k, Eigen::Vector3d::Constant(NAN), {}});
      continue;
    }
    const Eigen::Vector3d p = sliderPosition(request.tool_poses[i], request.tail, request.placements[k], request.z_min);
    std::vector<Eigen::Vector3d> cable = cableThroughSlider(tail_world, p, request.anchor, request.cable);
    if (foldAtSlider(cable) <= request.max_fold) {
      tries.push_back({k, p, std::move(cable)});
      continue;
    }
    const Eigen::Vector3d turned = turnedTowardsAnchor(request, i, k, tail_world);
    cable = cableThroughSlider(tail_world, turned, request.anchor, request.cable);
    if (foldAtSlider(cable) <= request.max_fold) tries.push_back({k, turned, std::move(cable)});
  }
  return tries;
}

TrackState skippedState(const SliderCandidateRequest& request, size_t i, CandidateVerdict verdict);

// One variant's attempt at one state: the placements in turn until one is
// kept, IK seeded from `seed`. The IK's random restarts depend on the state
// and placement only, not on the variant or the order states are visited in.
TrackState evaluateState(CollisionScene& scene, const ArmChain& arm, const SliderCandidateRequest& request,
                         size_t g, int offset, size_t i, const std::vector<double>& seed, int neighbour_placement,
                         SliderCandidates& out) {
  IkOptions relaxed_ik = request.ik;
  relaxed_ik.max_attempts = std::min(request.ik.max_attempts, request.relaxed_ik_attempts);
  const Eigen::Vector3d tail_world = request.tool_poses[i] * request.tail;
  TrackState state;
  bool reported = false;
  for (PlacementTry& t : placementTries(request, i, neighbour_placement, tail_world)) {
    const int k = t.k;
    const Eigen::Vector3d p = std::isnan(t.position.x())
        ? sliderPosition(request.tool_poses[i], request.tail, request.placements[k], request.z_min)
        : t.position;
    std::vector<Eigen::Vector3d> cable =
        t.cable.empty() ? cableThroughSlider(tail_world, p, request.anchor, request.cable) : std::move(t.cable);
    const Eigen::Isometry3d slider = sliderPose(p, cable[2]);  // the hole along the cable leaving S
    Eigen::VectorXd q;
    const CandidateVerdict verdict =
        !cableReaches(tail_world, p, request.anchor, request.cable)
            ? CandidateVerdict::CableTooShort
            : tryPlacement(scene, arm, slider * request.tcp_in_slider[g], cable, tail_world, p, request,
                           request.all_arms[i], offset, seed, Rng::derive(i, static_cast<uint64_t>(k)),
                           k == 0 ? request.ik : relaxed_ik, out, q);
    // A discarded state reports the first try of Eq. 5.
    if ((k == 0 && !reported) || verdict == CandidateVerdict::Kept) {
      state = TrackState{verdict, -1, p, slider, std::move(cable), {}};
      reported = true;
    }
    if (verdict != CandidateVerdict::Kept) continue;
    state.placement = k;
    state.q = q;
    break;
  }
  if (!reported) state = skippedState(request, i, CandidateVerdict::FoldsAtSlider);  // Eq. 5 had no try
  return state;
}

// A state a variant is not tried at, inside a run it cannot hold: Eq. 5's
// slider and cable, and the verdict of the run's last state tried.
TrackState skippedState(const SliderCandidateRequest& request, size_t i, CandidateVerdict verdict) {
  const Eigen::Vector3d tail_world = request.tool_poses[i] * request.tail;
  const Eigen::Vector3d p = sliderPosition(request.tool_poses[i], request.tail, request.placements[0], request.z_min);
  std::vector<Eigen::Vector3d> cable = cableThroughSlider(tail_world, p, request.anchor, request.cable);
  const Eigen::Isometry3d slider = sliderPose(p, cable[2]);
  return TrackState{verdict, -1, p, slider, std::move(cable), {}};
}

// From a state the track failed at, the strides ahead (see followTrack);
// fills the states it settles and returns the next state to try in order.
size_t skipFailingRun(CollisionScene& scene, const ArmChain& arm, const SliderCandidateRequest& request, size_t g,
                      int offset, size_t failed, size_t& stride, const std::vector<double>& previous,
                      int previous_placement, std::vector<TrackState>& track, SliderCandidates& out) {
  const size_t n = track.size();
  const size_t max_skip = static_cast<size_t>(std::max(1, request.max_skip));
  while (true) {
    if (max_skip == 1 || failed + 1 >= n) return failed + 1;
    const size_t j = std::min(failed + stride, n - 1);
    stride = std::min(2 * stride, max_skip);
    if (j == failed + 1) return j;
    TrackState ahead = evaluateState(scene, arm, request, g, offset, j, previous, previous_placement, out);
    if (ahead.verdict != CandidateVerdict::Kept) {
      for (size_t m = failed + 1; m < j; ++m) track[m] = skippedState(request, m, ahead.verdict);
      track[j] = std::move(ahead);
      failed = j;
      continue;
    }
    std::vector<double> later(ahead.q.data(), ahead.q.data() + ahead.q.size());
    int later_placement = ahead.placement;
    size_t m = j - 1;
    for (; m > failed; --m) {
      track[m] = evaluateState(scene, arm, request, g, offset, m, later, later_placement, out);
      if (track[m].verdict != CandidateVerdict::Kept) break;
      later.assign(track[m].q.data(), track[m].q.data() + track[m].q.size());
      later_placement = track[m].placement;
    }
    for (size_t s = failed + 1; s < m; ++s) track[s] = skippedState(request, s, track[m].verdict);
    track[j] = std::move(ahead);
    return j + 1;
  }
}

// The slider held in variant g along the whole path, IK seeded from the
// track's last kept solution so that a track stays on one branch of the
// arm's solutions as long as it can. A state the variant cannot hold costs
// every placement's IK with its restarts, and such states come in runs (a
// wrist at its limit stays there while the tool moves on), so after a
// failure the track looks ahead in doubling strides (up to max_skip): when
// the state ahead fails too, the states between are taken to fail; when it
// is held, the track walks back from it, seeded by each later solution,
// to the first state it cannot hold. With max_skip 1 every state is tried.
std::vector<TrackState> followTrack(CollisionScene& scene, const ArmChain& arm, const SliderCandidateRequest& request,
                                    size_t g, int offset, SliderCandidates& out) {
  const size_t n = request.tool_poses.size();
  std::vector<TrackState> track(n);
  std::vector<double> previous = request.seed;
  int previous_placement = 0;
  size_t i = 0, stride = 1;
  auto keep = [&](const TrackState& t) {
    previous.assign(t.q.data(), t.q.data() + t.q.size());
    previous_placement = t.placement;
  };
  while (i < n) {
    track[i] = evaluateState(scene, arm, request, g, offset, i, previous, previous_placement, out);
    if (track[i].verdict == CandidateVerdict::Kept) {
      keep(track[i]);
      stride = 1;
      ++i;
      continue;
    }
    i = skipFailingRun(scene, arm, request, g, offset, i, stride, previous, previous_placement, track, out);
    if (i > 0 && track[i - 1].verdict == CandidateVerdict::Kept) keep(track[i - 1]), stride = 1;
  }
  return track;
}

// Every variant's track. The tracks are independent of each other (a
// track's IK streams depend on the state and placement only), so they are
// shared out over the scene's threads, variant g to thread g mod threads,
// each thread on its own copy of the scene: the answer is the serial one.
std::vector<std::vector<TrackState>> followTracks(CollisionScene& scene, const ArmChain& arm,
                                                  const SliderCandidateRequest& request, int offset,
                                                  SliderCandidates& out) {
  const size_t variants = request.tcp_in_slider.size();
  std::vector<std::vector<TrackState>> tracks(variants);
  const int threads = static_cast<int>(std::min<size_t>(static_cast<size_t>(scene.threads()), variants));
  if (threads <= 1) {
    for (size_t g = 0; g < variants; ++g) tracks[g] = followTrack(scene, arm, request, g, offset, out);
    return tracks;
  }
  std::vector<CollisionScene*> scenes{&scene};
  for (CollisionScene* copy : scene.workerCopies(threads - 1)) scenes.push_back(copy);
  std::vector<SliderCandidates> counts(threads);
  runOnThreads(threads, [&](int t) {
    for (size_t g = static_cast<size_t>(t); g < variants; g += static_cast<size_t>(threads)) {
      tracks[g] = followTrack(*scenes[t], arm, request, g, offset, counts[t]);
    }
  });
  scene.collectWorkerCounts();
  for (const SliderCandidates& c : counts) {
    out.ik_calls += c.ik_calls;
    out.collision_checks += c.collision_checks;
  }
  return tracks;
}

// Per state, the variant whose solutions make the arm's motion shortest
// over the whole path (the sum of the largest joint step between kept
// states, from the seed): a greedy nearest choice flips the wrist where
// its branch runs out, and the arm then swings round while the tool
// waits. States no variant keeps are skipped (the connection bridges them).
std::vector<int> shortestVariants(const std::vector<std::vector<TrackState>>& tracks,
                                  const std::vector<double>& seed) {
  const size_t variants = tracks.size(), n = tracks.front().size();
  const Eigen::Map<const Eigen::VectorXd> start(seed.data(), static_cast<Eigen::Index>(seed.size()));
  std::vector<int> choice(n, -1);
  std::vector<double> cost(variants, INFINITY);
  std::vector<std::vector<int>> back(n);
  std::vector<int> before(n, -1);
  int last = -1;
  for (size_t i = 0; i < n; ++i) {
    bool any = false;
    for (size_t g = 0; g < variants; ++g) any = any || tracks[g][i].verdict == CandidateVerdict::Kept;
    if (!any) continue;
    std::vector<double> next(variants, INFINITY);
    back[i].assign(variants, -1);
    for (size_t g = 0; g < variants; ++g) {
      if (tracks[g][i].verdict != CandidateVerdict::Kept) continue;
      const Eigen::VectorXd& q = tracks[g][i].q;
      if (last < 0) {
        next[g] = (q - start).cwiseAbs().maxCoeff();
        continue;
      }
      for (size_t h = 0; h < variants; ++h) {
        if (!std::isfinite(cost[h])) continue;
        const double c = cost[h] + (q - tracks[h][last].q).cwiseAbs().maxCoeff();
        if (c < next[g]) next[g] = c, back[i][g] = static_cast<int>(h);
      }
    }
    before[i] = last;
    cost = std::move(next);
    last = static_cast<int>(i);
  }
  if (last < 0) return choice;
  int g = static_cast<int>(std::min_element(cost.begin(), cost.end()) - cost.begin());
  for (int i = last; i >= 0; i = before[i]) {
    choice[i] = g;
    g = back[i][g];
  }
  return choice;
}

}  // namespace

Eigen::Vector3d sliderPosition(const Eigen::Isometry3d& tool_pose, const Eigen::Vector3d& tail,
                               const SliderPlacement& placement, double z_min) {
  Eigen::Vector3d p = tool_pose * tail + tool_pose.linear() * placement.in_tool;
  p.z() = std::max(p.z() + placement.lift, z_min);
  return p;
}

SliderCandidates sliderCandidates(CollisionScene& scene, const SliderCandidateRequest& request) {
  const RobotModel& model = scene.model();
  const ArmChain& arm = model.arm(request.slider_arm);
  const int dof = arm.dof();
  const int offset = model.armOffset(request.slider_arm);
  const size_t n = request.tool_poses.size();
  if (request.all_arms.size() != n) throw std::invalid_argument("all_arms: one configuration per tool pose");
  if (static_cast<int>(request.seed.size()) != dof) throw std::invalid_argument("seed: wrong size");
  if (request.tcp_in_slider.empty()) throw std::invalid_argument("tcp_in_slider: no slider grasps");
  if (request.placements.empty()) throw std::invalid_argument("placements: none given");
  for (const SliderPlacement& placement : request.placements) {
    if (!(placement.in_tool.norm() > 1e-6) || !placement.in_tool.allFinite() || !std::isfinite(placement.lift)) {
      throw std::invalid_argument("placements: every T -> S offset must be finite and non-zero");
    }
  }

  for (size_t i = 0; i < n; ++i) {
    if (request.all_arms[i].size() != static_cast<size_t>(scene.totalArmDof())) {
      throw std::invalid_argument("all_arms[" + std::to_string(i) + "]: wrong size");
    }
  }
  SliderCandidates out;
  scene.attachObject(request.slider_object, request.slider_arm, request.slider_in_tcp, request.touch_links);
  const std::vector<std::vector<TrackState>> tracks = followTracks(scene, arm, request, offset, out);
  const std::vector<int> choice = shortestVariants(tracks, request.seed);
  out.positions.resize(n);
  out.slider_poses.resize(n);
  out.grasp = choice;
  out.placement.assign(n, -1);
  out.cables.resize(n);
  out.q.assign(n, {});
  out.verdict.assign(n, CandidateVerdict::NoIk);
  for (size_t i = 0; i < n; ++i) {
    if (choice[i] >= 0) {
      const TrackState& t = tracks[choice[i]][i];
      out.positions[i] = t.position;
      out.slider_poses[i] = t.pose;
      out.cables[i] = t.cable;
      out.verdict[i] = t.verdict;
      out.placement[i] = t.placement;
      out.q[i].assign(t.q.data(), t.q.data() + t.q.size());
      continue;
    }
    // Discarded: Eq. 5's position, and how far any variant got there.
    const TrackState& first = tracks.front()[i];
    out.positions[i] = first.position;
    out.slider_poses[i] = first.pose;
    out.cables[i] = first.cable;
    // (the verdicts are ordered by progress; too short is the same for all)
    for (const auto& track : tracks) out.verdict[i] = std::max(out.verdict[i], track[i].verdict);
  }
  return out;
}

}  // namespace tetherplan
