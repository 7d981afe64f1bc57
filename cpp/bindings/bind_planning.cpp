// planning/: plan_arm (RRT-Connect for one arm), the timed bridge over a
// CMMS gap and the dual bridge over a stretch no timed bridge crosses.
#include <cmath>
#include <cstdint>
#include <string>

#include <pybind11/stl.h>

#include "bindings.hpp"
#include "tetherplan/planning/dual_bridge.hpp"
#include "tetherplan/planning/plan_arm.hpp"
#include "tetherplan/planning/timed_bridge.hpp"

namespace tetherplan::bindings {

namespace {

struct PlanArmResult {
  PlanStatus status = PlanStatus::NoPath;
  std::string reason;  // for a person: names the joint, the pairs or the limit
  Array path;          // (M, dof) discretised, start and goal included; (0, dof) on failure
  int waypoints = 0;   // before discretisation, after shortcutting
  bool direct = false;  // the straight segment was valid: no RRT needed
  std::uint64_t validity_checks = 0;
  int nodes = 0;  // RRT-Connect's tree nodes
  double seconds = 0.0;
};

struct TimedBridgeArrays {
  PlanStatus status = PlanStatus::NoPath;
  std::string reason;
  IntArray index;  // (M,) the other arm's state index per planned state (start excluded)
  Array q;         // (M, dof) the moving arm's joints
  long validity_checks = 0;
  int nodes = 0;
};

struct DualBridgeArrays {
  PlanStatus status = PlanStatus::NoPath;
  std::string reason;
  Array q;  // (M, tool dof + cable dof) both arms' joints per planned state (start excluded)
  long validity_checks = 0;
  int nodes = 0;
};

// (tail in TCP (3,), normal in TCP (3,), length, anchor (3,)[, alternative
// offsets in TCP (K, 3), the slider end's lowest height, the centre (3,)
// and radius of the cable arm's reach]) into the request.
void toolCableArg(const py::object& tool_cable, PlanRequest& request) {
  if (tool_cable.is_none()) return;
  const py::tuple c = tool_cable.cast<py::tuple>();
  if (c.size() != 4 && c.size() != 8) {
    throw py::value_error(
        "tool_cable: expected (tail, normal, length, anchor[, alternative offsets, lowest slider z, reach centre, "
        "reach radius])");
  }
  if (c.size() == 8) {
    const Array offsets = c[4].cast<Array>();
    if (offsets.ndim() != 2 || offsets.shape(1) != 3) {
      throw py::value_error("tool_cable alternative offsets: expected a (K, 3) array");
    }
    const auto o = offsets.unchecked<2>();
    for (py::ssize_t k = 0; k < offsets.shape(0); ++k) {
      const Eigen::Vector3d v(o(k, 0), o(k, 1), o(k, 2));
      if (!v.allFinite() || !(v.norm() > 0.0)) {
        throw py::value_error("tool_cable alternative offsets: row " + std::to_string(k) +
                              " is not a finite, non-zero offset");
      }
      request.cable_alternatives_in_tcp.push_back(v);
    }
    request.cable_min_slider_z = c[5].cast<double>();
    if (std::isnan(request.cable_min_slider_z)) throw py::value_error("tool_cable: the lowest slider z is NaN");
    request.cable_reach_center = vec3(c[6].cast<Array>(), "tool_cable reach centre");
    request.cable_reach_radius = c[7].cast<double>();
    if (!(request.cable_reach_radius >= 0.0) || !std::isfinite(request.cable_reach_radius)) {
      throw py::value_error("tool_cable: the reach radius must be a finite number >= 0 (0: no bound)");
    }
  }
  request.cable_tail_in_tcp = vec3(c[0].cast<Array>(), "tool_cable tail");
  request.cable_normal_in_tcp = vec3(c[1].cast<Array>(), "tool_cable normal");
  request.cable_length = c[2].cast<double>();
  request.cable_anchor = vec3(c[3].cast<Array>(), "tool_cable anchor");
  if (!(request.cable_length > 0.0) || !std::isfinite(request.cable_length)) {
    throw py::value_error("tool_cable: the length must be positive");
  }
}

PlanArmResult planArmArg(CollisionScene& scene, const std::string& arm, const Array& start, const Array& goal,
                         const Array& all_arms, const py::object& other_path, double resolution, double time_limit,
                         std::uint64_t seed, int shortcut_rounds, const py::object& tool_cable, int max_nodes) {
  PlanRequest request;
  toolCableArg(tool_cable, request);
  request.arm = arm;
  const int dof = scene.model().arm(arm).dof();
  const int total = scene.totalArmDof();
  request.start = jointCopy(start, dof, "q_start");
  request.goal = jointCopy(goal, dof, "q_goal");
  request.all_arms = jointCopy(all_arms, total, "q_other");
  if (!other_path.is_none()) {
    const Array path = other_path.cast<Array>();
    requireShape(path, {-1, total}, "other_path");
    for (py::ssize_t i = 0; i < path.shape(0); ++i) {
      request.other_path.emplace_back(path.data() + i * total, path.data() + (i + 1) * total);
    }
  }
  request.resolution = resolution;
  request.time_limit = time_limit;
  request.max_nodes = max_nodes;
  request.seed = seed;
  request.shortcut_rounds = shortcut_rounds;
  PlanResult r;
  {
    py::gil_scoped_release release;
    r = planArm(scene, request);
  }
  return PlanArmResult{r.status, r.reason, rowsArray(r.path, dof), r.waypoints, r.direct, r.validity_checks,
                       r.nodes, r.seconds};
}

// The bridges' bounds on the cable at the slider, refused unless positive.
void boundsArg(double max_fold, double max_tilt) {
  if (!(max_fold > 0.0)) throw py::value_error("max_fold: expected a positive angle (rad), got " + std::to_string(max_fold));
  if (!(max_tilt > 0.0)) throw py::value_error("max_tilt: expected a positive angle (rad), got " + std::to_string(max_tilt));
}

// The held cable's arrays into a bridge request's HeldCable part.
void heldCableArg(HeldCable& held, const Array& tail, const Array& tail_normal, const Array& anchor,
                  const Array& slider_in_tcp, const CableShapeOptions& cable, double max_bend) {
  held.tail = vec3(tail, "tail");
  held.tail_normal = vec3(tail_normal, "tail_normal");
  held.anchor = vec3(anchor, "anchor");
  held.slider_in_tcp = poseArg(slider_in_tcp, "slider_in_tcp");
  held.cable = cable;
  held.max_bend = max_bend;
}

TimedBridgeArrays timedBridgeArg(CollisionScene& scene, const std::string& arm, const Array& start,
                                 const Array& goal, const Array& others, const Array& tool_poses, const Array& tail,
                                 const Array& tail_normal, const Array& anchor, const Array& slider_in_tcp,
                                 const CableShapeOptions& cable, double max_bend, double resolution,
                                 double time_limit, std::uint64_t seed, int max_nodes, double max_fold,
                                 double max_tilt) {
  boundsArg(max_fold, max_tilt);
  TimedBridgeRequest r;
  r.arm = arm;
  const int dof = scene.model().arm(arm).dof();
  r.start = jointCopy(start, dof, "start");
  r.goal = jointCopy(goal, dof, "goal");
  const int total = scene.totalArmDof();
  requireShape(others, {-1, total}, "others");
  const py::ssize_t n = others.shape(0);
  for (py::ssize_t i = 0; i < n; ++i) r.others.emplace_back(others.data() + i * total, others.data() + (i + 1) * total);
  r.tool_poses = poseStack(tool_poses, "tool_poses", n);
  heldCableArg(r, tail, tail_normal, anchor, slider_in_tcp, cable, max_bend);
  r.max_fold = max_fold;
  r.max_tilt = max_tilt;
  r.resolution = resolution;
  r.time_limit = time_limit;
  r.max_nodes = max_nodes;
  r.seed = seed;
  TimedBridgeResult result;
  {
    py::gil_scoped_release release;
    result = planTimedBridge(scene, r);
  }
  return TimedBridgeArrays{result.status, result.reason, intArray(result.index), rowsArray(result.q, dof),
                           result.validity_checks, result.nodes};
}

DualBridgeArrays dualBridgeArg(CollisionScene& scene, const std::string& tool_arm, const std::string& cable_arm,
                               const Array& start, const Array& goal, const Array& all_arms, const Array& tool_in_tcp,
                               const Array& tail, const Array& tail_normal, const Array& anchor,
                               const Array& slider_in_tcp, const CableShapeOptions& cable, double max_bend,
                               double resolution, double time_limit, std::uint64_t seed, int max_nodes,
                               double max_fold, double max_tilt) {
  boundsArg(max_fold, max_tilt);
  DualBridgeRequest r;
  r.tool_arm = tool_arm;
  r.cable_arm = cable_arm;
  const int dof = scene.model().arm(tool_arm).dof() + scene.model().arm(cable_arm).dof();
  r.start = jointCopy(start, dof, "start");
  r.goal = jointCopy(goal, dof, "goal");
  r.all_arms = jointCopy(all_arms, scene.totalArmDof(), "all_arms");
  r.tool_in_tcp = poseArg(tool_in_tcp, "tool_in_tcp");
  heldCableArg(r, tail, tail_normal, anchor, slider_in_tcp, cable, max_bend);
  r.max_fold = max_fold;
  r.max_tilt = max_tilt;
  r.resolution = resolution;
  r.time_limit = time_limit;
  r.max_nodes = max_nodes;
  r.seed = seed;
  DualBridgeResult result;
  {
    py::gil_scoped_release release;
    result = planDualBridge(scene, r);
  }
  return DualBridgeArrays{result.status, result.reason, rowsArray(result.q, dof), result.validity_checks,
                          result.nodes};
}

void bindResults(py::module_& m) {
  py::class_<PlanArmResult>(m, "PlanArmResult", "One plan_arm query: its status, reason and path.")
      .def_readonly("status", &PlanArmResult::status)
      .def_property_readonly("success", [](const PlanArmResult& r) { return r.status == PlanStatus::Ok; })
      .def_readonly("reason", &PlanArmResult::reason)
      .def_readonly("path", &PlanArmResult::path)
      .def_readonly("waypoints", &PlanArmResult::waypoints)
      .def_readonly("direct", &PlanArmResult::direct)
      .def_readonly("validity_checks", &PlanArmResult::validity_checks)
      .def_readonly("nodes", &PlanArmResult::nodes)
      .def_readonly("seconds", &PlanArmResult::seconds)
      .def("__repr__", [](const PlanArmResult& r) {
        return Repr("PlanArmResult").field("status", std::string("PlanStatus.") + statusName(r.status))
            .text("reason", r.reason).array("path", r.path).integer("waypoints", r.waypoints)
            .flag("direct", r.direct).str();
      });
  py::class_<TimedBridgeArrays>(m, "TimedBridge", "A timed bridge over a CMMS gap: its status, reason and states.")
      .def_readonly("status", &TimedBridgeArrays::status)
      .def_property_readonly("success", [](const TimedBridgeArrays& r) { return r.status == PlanStatus::Ok; })
      .def_readonly("reason", &TimedBridgeArrays::reason)
      .def_readonly("index", &TimedBridgeArrays::index)
      .def_readonly("q", &TimedBridgeArrays::q)
      .def_readonly("validity_checks", &TimedBridgeArrays::validity_checks)
      .def_readonly("nodes", &TimedBridgeArrays::nodes)
      .def("__repr__", [](const TimedBridgeArrays& r) {
        return Repr("TimedBridge").field("status", std::string("PlanStatus.") + statusName(r.status))
            .text("reason", r.reason).array("q", r.q).integer("nodes", r.nodes).str();
      });
  py::class_<DualBridgeArrays>(m, "DualBridge", "Both arms over a CMMS stretch: its status, reason and states.")
      .def_readonly("status", &DualBridgeArrays::status)
      .def_property_readonly("success", [](const DualBridgeArrays& r) { return r.status == PlanStatus::Ok; })
      .def_readonly("reason", &DualBridgeArrays::reason)
      .def_readonly("q", &DualBridgeArrays::q)
      .def_readonly("validity_checks", &DualBridgeArrays::validity_checks)
      .def_readonly("nodes", &DualBridgeArrays::nodes)
      .def("__repr__", [](const DualBridgeArrays& r) {
        return Repr("DualBridge").field("status", std::string("PlanStatus.") + statusName(r.status))
            .text("reason", r.reason).array("q", r.q).integer("nodes", r.nodes).str();
      });
}

}  // namespace

void bindPlanning(py::module_& m) {
  bindResults(m);
  m.def("plan_arm", &planArmArg, py::arg("scene"), py::arg("arm"), py::arg("q_start"), py::arg("q_goal"),
        py::arg("q_all"), py::arg("other_path") = py::none(), py::arg("resolution") = 0.02,
        py::arg("time_limit") = 1.0, py::arg("seed") = 0, py::arg("shortcut_rounds") = 100,
        py::arg("tool_cable") = py::none(), py::arg("max_nodes") = PlanRequest().max_nodes,
        "RRT-Connect for one arm with the others at q_all (or sweeping other_path): a PlanArmResult.");
  m.def("timed_bridge", &timedBridgeArg, py::arg("scene"), py::arg("arm"), py::arg("start"), py::arg("goal"),
        py::arg("others"), py::arg("tool_poses"), py::arg("tail"), py::arg("tail_normal"), py::arg("anchor"),
        py::arg("slider_in_tcp"), py::arg("cable"), py::arg("max_bend"), py::arg("resolution"),
        py::arg("time_limit"), py::arg("seed"), py::arg("max_nodes") = TimedBridgeRequest().max_nodes,
        py::arg("max_fold") = TimedBridgeRequest().max_fold, py::arg("max_tilt") = TimedBridgeRequest().max_tilt,
        "The slider arm over a CMMS gap: a TimedBridge.");
  m.def("dual_bridge", &dualBridgeArg, py::arg("scene"), py::arg("tool_arm"), py::arg("cable_arm"), py::arg("start"),
        py::arg("goal"), py::arg("all_arms"), py::arg("tool_in_tcp"), py::arg("tail"), py::arg("tail_normal"),
        py::arg("anchor"), py::arg("slider_in_tcp"), py::arg("cable"), py::arg("max_bend"), py::arg("resolution"),
        py::arg("time_limit"), py::arg("seed"), py::arg("max_nodes") = DualBridgeRequest().max_nodes,
        py::arg("max_fold") = DualBridgeRequest().max_fold, py::arg("max_tilt") = DualBridgeRequest().max_tilt,
        "Both arms (tool arm's joints, then the cable arm's) over a CMMS stretch: a DualBridge.");
}

}  // namespace tetherplan::bindings
