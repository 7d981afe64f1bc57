// The collision scene: robot links posed by FK, obstacles, objects attached
// to a hand, and the cable as a chain of capsules, checked with FCL.
//
// A query takes the configurations of all arms (concatenated in the model's
// arm order) and optionally a cable polyline; it poses every moving body,
// then runs the narrow phase only on pairs that the allowed-collision matrix
// keeps and whose bounding spheres overlap. The narrow phase decides a pair
// from conservative capsules and boxes around and inside each shape where
// they are clear of each other, in closed form, and asks FCL only about
// the pairs left in between; names are resolved to integers once per change
// of the geometry, so no query compares strings. Static bodies (obstacles, free
// objects) sit in a bounding-volume tree, so a moving body or a cable
// segment meets only those near it: the cost of a query grows with the
// obstacles near the robot, not with all of them.
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Geometry>

#include "tetherplan/collision/shape.hpp"
#include "tetherplan/collision/volumes.hpp"
#include "tetherplan/model/robot_model.hpp"

namespace tetherplan {

// The cable for one query: K >= 2 points from the tail point T outwards.
struct CablePolyline {
  const double* points = nullptr;  // K x 3, row-major
  int count = 0;
};

class StaticTree;
class JointPairMap;

// Every colliding pair of each state of a path: the distinct pairs by name,
// sorted, and per state the indices of its pairs into them, sorted.
struct PathContacts {
  std::vector<NamePair> pairs;
  std::vector<std::vector<int>> states;
};

class CollisionScene {
 public:
  explicit CollisionScene(const RobotModel& model);
  ~CollisionScene();
  CollisionScene(const CollisionScene&) = delete;
  CollisionScene& operator=(const CollisionScene&) = delete;

  const RobotModel& model() const { return model_; }
  int totalArmDof() const { return total_dof_; }

  // --- geometry -----------------------------------------------------------
  void addLinkShape(const std::string& link, const Shape& shape, const Eigen::Isometry3d& offset);
  // Two names (links, objects, "cable") that are never checked against each other.
  void allowCollision(const std::string& a, const std::string& b);
  void disallowCollision(const std::string& a, const std::string& b);
  bool isAllowed(const std::string& a, const std::string& b) const;
  std::vector<NamePair> allowedPairs() const;

  // Obstacles and free objects: fixed in the world at `pose` until moved.
  void addObject(const std::string& name, const std::vector<Shape>& shapes,
                 const std::vector<Eigen::Isometry3d>& offsets, const Eigen::Isometry3d& pose);
  void setObjectPose(const std::string& name, const Eigen::Isometry3d& pose);
  // An object fixed in `arm`'s TCP frame at `object_in_tcp`, never checked
  // against `touch_links` (e.g. the fingers holding it).
  void attachObject(const std::string& name, const std::string& arm,
                    const Eigen::Isometry3d& object_in_tcp, const std::vector<std::string>& touch_links);
  // Back to a free object at its current world pose for `arm_q`.
  void detachObject(const std::string& name, const double* arm_q);
  void removeObject(const std::string& name);
  bool hasObject(const std::string& name) const;
  std::vector<std::string> objectNames() const;
  std::vector<std::string> linkNamesWithGeometry() const;
  // The link pairs whose distance a grid over the joints between them
  // bounds (scene_pair_maps.cpp): the links, the grid's points, and the
  // most the bound can fall short of the distance.
  struct JointPairMapInfo {
    std::string upper, lower;
    int points = 0;
    double worst_loss = 0.0;
  };
  std::vector<JointPairMapInfo> jointPairMaps();

  // Cable capsules: radius; the first `tail_trim` metres from T are not
  // checked (the cable leaves the tool there); names in `ignore` are never
  // checked against the cable (e.g. the fingers holding the slider). Robot
  // links are kept `robot_margin` further from the cable than its radius
  // (the rest of the scene is not): a cable that bends and sags strays
  // about a centimetre from its straight model.
  void setCableOptions(double radius, double tail_trim, const std::vector<std::string>& ignore,
                       double robot_margin = 0.0);

  // --- queries (thread-safe; one query at a time per scene) ----------------
  bool isValid(const double* arm_q, const CablePolyline& cable);
  // isValid over only the pairs in which something moves with `arm` (its
  // links downstream of its joints, the objects it holds, the cable): the
  // same answer when every other pair is known free at this configuration
  // of the other arms, as a planner of that arm knows once its start passed
  // isValid with them there.
  bool isValidMoving(const double* arm_q, const CablePolyline& cable, const std::string& arm);
  // isValidMoving without a cable, answered with how far `arm` may move
  // from here: -1 when arm_q collides; otherwise the largest k <= cap for
  // which every configuration whose joint j of `arm` differs from arm_q by
  // at most k * step[j] (the other arms where they are) is valid as well.
  // Proved from lower bounds on the moving pairs' distances against bounds
  // on how far each body can move (RobotModel::reachBelow), never guessed.
  int freeStepsMoving(const double* arm_q, const std::string& arm, const double* step, int cap);
  std::vector<NamePair> collisions(const double* arm_q, const CablePolyline& cable);
  // collisions() for `count` states (rows of totalArmDof() values; cables[s]
  // for state s, or none when `cables` is null) in one pass under one lock,
  // with no name compared or copied per state.
  PathContacts contactsAlong(const double* arm_qs, int count, const CablePolyline* cables);
  DistanceAnswer distance(const double* arm_q, const CablePolyline& cable);
  // Whether the polyline, as capsules of `radius`, meets any shape of the
  // given robot links (indices into the model's links) at arm_q: the rest
  // of the scene, and the cable options, play no part.
  bool polylineMeetsLinks(const double* arm_q, const CablePolyline& line, double radius,
                          const std::vector<int>& links);
  // Every colliding pair of robot links, with no allowed-collision filter
  // except same-link pairs: used to build the allowed-collision matrix.
  std::vector<NamePair> allRobotContacts(const double* arm_q);

  // contactsAlong splits a long path's states over this many threads, each
  // on its own copy of the scene (the answer is the same for any number).
  // Default: the machine's cores, or the TETHERPLAN_THREADS environment
  // variable where it is set. At least 1.
  void setThreads(int threads);
  int threads() const { return threads_; }

  // `count` worker copies of this scene as it is now, for one call that
  // spreads its queries over threads (one thread per copy). Valid until this
  // scene is next changed or asked for copies again; the checks made on
  // them are added to this scene's counts by collectWorkerCounts.
  std::vector<CollisionScene*> workerCopies(int count);
  void collectWorkerCounts();

  std::uint64_t checkCount() const { return check_count_; }
  std::uint64_t narrowPhaseCount() const { return narrow_count_; }

 private:
  struct Body;
  // Matrix: pairs the allowed-collision matrix keeps, static bodies through
  // the tree (only those near a moving body); Every: the same pairs with
  // every static body (distances); SelfOnly: robot link pairs.
  enum class Filter { Matrix, Every, SelfOnly };
  void poseBodies(const double* arm_q);
  void poseCable(const CablePolyline& cable);
  static std::unique_ptr<Body> cableBody(double radius);
  // The capsule a -> b (`length` apart) of `radius` as `body`, posed in the world.
  static void poseSegment(Body& body, const Eigen::Vector3d& a, const Eigen::Vector3d& b, double length,
                          double radius);
  void rebuildPairs();
  void rebuildTree();
  void rebuildOwners();
  bool keepPair(const Body& a, const Body& b) const;  // the matrix, touch links and same-owner rule
  const Volumes& posedVolumes(const Body& body);  // and its world pose (worldOf)
  const Eigen::Isometry3d& worldOf(const Body& body) const;
  // The link a moving body moves with (its arm's tip link for an attached
  // object), and the body's pose in that link's frame.
  int carrierLink(const Body& body) const;
  static Eigen::Isometry3d inCarrier(const Body& body);
  static constexpr std::uint32_t kAllArms = ~std::uint32_t{0};
  // Pairs for `filter`; with `arms` other than kAllArms, only those in which
  // a body moving with one of those arms (or the cable) takes part.
  template <typename Visit>
  void forEachCandidatePair(Filter filter, Visit&& visit, std::uint32_t arms = kAllArms);
  // The moving-moving part of forEachCandidatePair; false if visit stopped.
  template <typename Visit>
  bool forMovingPairs(Filter filter, Visit&& visit, std::uint32_t arms);
  bool isValidPairs(const double* arm_q, const CablePolyline& cable, std::uint32_t arms);
  // Per state in [begin, end), the owner-id pairs that collide (each once).
  void contactIdsAlong(const double* arm_qs, int begin, int end, const CablePolyline* cables,
                       std::vector<std::vector<std::pair<int, int>>>& ids);
  // contactIdsAlong over all states, split over worker copies on threads.
  void contactIdsInParallel(const double* arm_qs, int count, const CablePolyline* cables, int threads,
                            std::vector<std::vector<std::pair<int, int>>>& ids);
  // The k-th worker copy, brought up to this scene's geometry (scene_workers.cpp).
  CollisionScene& worker(size_t k);
  std::vector<CollisionScene*> copiesLocked(int count);
  void collectCountsLocked();
  static int defaultThreads();
  // Fewer states than this per thread and the copies and threads cost more
  // than they save (a state takes a few microseconds).
  static constexpr int kStatesPerThread = 48;
  void copyGeometryFrom(const CollisionScene& other);
  // visit(s) for the static bodies near a sphere (all of them with `every`);
  // false if visit stopped.
  template <typename Visit>
  bool forStaticNear(const Eigen::Vector3d& center, double radius, bool every, Visit&& visit);
  bool bodiesCollide(const Body& a, const Body& b);
  // A lower bound on the distance of a pair whose spheres meet, or -1 when
  // they collide; any bound of at least `enough` will do (scene_clearance.cpp).
  double bodiesClearance(const Body& a, const Body& b, double enough);
  // Per arm and body, how far a unit turn of each of the arm's joints can
  // move any point of the body (kMaxArmDof per body).
  void rebuildReach();
  // freeStepsMoving's per-body speeds for a step of `arm_index`'s joints:
  // speeds_, and each body's joint_speed and joint_mask.
  void setStepSpeeds(int arm_index, const double* step);
  // The JointPairMaps of the pairs that have one, built on first need
  // (scene_pair_maps.cpp); a null map for a pair that does not qualify.
  void rebuildPairMaps();
  std::shared_ptr<const JointPairMap> buildPairMap(const Body& a, const Body& b) const;
  // The pair's map's bound on its distance now, or 0 when it has none.
  double pairMapBound(const Body& a, const Body& b) const;
  int armIndexOf(const std::string& arm) const;

  RobotModel model_;
  std::vector<std::string> arm_names_;
  std::vector<std::vector<int>> arm_slots_;   // arm -> full-configuration slots
  std::vector<int> arm_tip_link_;             // arm -> link index of its TCP
  std::vector<std::uint32_t> link_arms_;      // link -> bit a set when it moves with arm a
  int total_dof_ = 0;
  std::vector<std::unique_ptr<Body>> bodies_;
  std::vector<std::unique_ptr<Body>> cable_bodies_;
  std::vector<std::unique_ptr<Body>> cable_halo_bodies_;  // the same segments, radius + robot margin
  int active_cable_segments_ = 0;
  double cable_radius_ = 0.004;
  double cable_tail_trim_ = 0.03;
  double cable_robot_margin_ = 0.0;
  std::set<std::string> cable_ignore_;
  std::set<NamePair> allowed_;
  std::vector<std::vector<int>> excluded_;   // owner id -> owner ids never checked with it, sorted
  std::vector<std::string> owner_names_;     // owner id -> name
  // Pairs (i, j), i < j, as rows: each first body once with its partners
  // side by side, so the sphere loop loads the first body's sphere once.
  struct PairRows {
    std::vector<int> first;   // per row, the first body
    std::vector<int> begin;   // per row, where its partners start; one more at the end
    std::vector<int> second;  // the partners, row after row
    void clear();
    void add(int i, int j);   // in order of i
    void finish();
  };
  PairRows pairs_;                     // moving x moving, kept by the matrix
  std::vector<PairRows> arm_pairs_;    // per arm, the pairs_ moving with it
  std::map<std::pair<const void*, const void*>, std::shared_ptr<const JointPairMap>> pair_maps_;  // by shapes
  bool pairs_dirty_ = true;
  std::vector<std::vector<double>> reach_weights_;  // per arm: body x kMaxArmDof
  struct ArmAxes {                                   // per arm joint
    std::vector<int> link;                           // the link it moves, its origin on the axis
    std::vector<Eigen::Vector3d> axis;               // in that link's frame
    std::vector<char> prismatic;
  };
  std::vector<ArmAxes> arm_axes_;
  bool reach_dirty_ = true;
  std::vector<double> speeds_;  // freeStepsMoving: per body, how far one step can move any point of it
  std::vector<int> moving_;                  // bodies that move with the arms
  std::vector<int> static_;                  // the others, in index order
  std::unique_ptr<StaticTree> tree_;
  std::vector<char> in_tree_;                // per body: reachable through tree_
  std::vector<int> loose_;                   // static bodies checked without the tree
  bool tree_dirty_ = true;
  // isValid tries the pair that collided last first: along a motion the
  // same pair tends to keep colliding. Cleared whenever the pairs change.
  const Body* last_hit_a_ = nullptr;
  const Body* last_hit_b_ = nullptr;
  // freeStepsMoving likewise tries first the pair that limited it last.
  const Body* last_limit_a_ = nullptr;
  const Body* last_limit_b_ = nullptr;
  std::vector<Eigen::Isometry3d> link_poses_;  // for posed_q_ when poses_known_
  Eigen::VectorXd posed_q_;
  bool poses_known_ = false;
  std::vector<char> link_moved_;             // per link: moved in the last poseBodies
  // Per body, its bounding sphere as posed: packed for the pair loop,
  // which reads nothing else for the pairs it drops.
  struct Sphere {
    double x, y, z, r;
  };
  std::vector<Sphere> spheres_;
  static Sphere sphereOf(const Body& body);
  static bool spheresMeet(const Sphere& a, const Sphere& b);
  Eigen::VectorXd q_full_;
  std::mutex mutex_;
  // Bumped by every change of geometry, poses of objects, pairs or cable
  // options: a worker copied at an older version is copied again.
  std::uint64_t geometry_version_ = 0;
  std::vector<std::unique_ptr<CollisionScene>> workers_;
  std::vector<std::uint64_t> worker_versions_;
  // The handed-out copies' counts (checks, narrow phase) when handed out.
  std::vector<std::pair<std::uint64_t, std::uint64_t>> handed_counts_;
  int threads_ = 1;
  std::uint64_t check_count_ = 0;
  std::uint64_t narrow_count_ = 0;
};

}  // namespace tetherplan
