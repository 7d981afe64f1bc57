// cable/: the angle accumulation A_cc, the modelled cable's shape and the
// CMMS slider candidates.
#include <cmath>
#include <string>
#include <vector>

#include <pybind11/eigen.h>
#include <pybind11/stl.h>

#include "bindings.hpp"
#include "tetherplan/cable/angle_accumulation.hpp"
#include "tetherplan/cable/cable_shape.hpp"
#include "tetherplan/cable/laid_cable.hpp"
#include "tetherplan/cable/rope_cable.hpp"
#include "tetherplan/cable/cmms_candidates.hpp"

namespace tetherplan::bindings {

namespace {

// angle_accumulation: SPEC §4's terms per state, and how hard they were to resolve.
struct AngleAccumulation {
  Array bending, phi, phi_unwrapped, acc, acc_ee, acc_tool;  // (N,) each
  int subdivisions = 0;       // intervals that needed bisection
  int midpoints = 0;          // interpolated states evaluated
  IntArray unresolved_steps;  // i of every interval i-1 -> i left ambiguous
};

// slider_candidates: per state of the path, the slider candidate kept (or why not).
struct SliderCandidateArrays {
  Array positions;     // (N, 3) S: the placement used (the first when discarded)
  Array slider_poses;  // (N, 4, 4)
  IntArray grasp;      // (N,) variant, -1 when discarded
  Array q;             // (N, dof), NaN rows when discarded
  IntArray verdict;    // (N,) int(Verdict.x)
  IntArray placement;  // (N,) index into the placements, -1 when discarded
  Array cables;        // (N, K, 3) T -> S -> anchor
  long ik_calls = 0;
  long collision_checks = 0;
};

AngleAccumulation angleAccumulationArg(const Array& tool_poses, const Array& anchors, const Array& tail,
                                       const Array& tail_normal, const Array& side_axis, double beta,
                                       int max_depth) {
  // NaN, rigidity and range checks live in the core, which names the argument too.
  requireShape(tool_poses, {-1, 4, 4}, "tool_poses");
  const py::ssize_t n = tool_poses.shape(0);
  requireShape(anchors, {n, 3}, "anchors");
  TailGeometry geometry;
  geometry.tail = shape3(tail, "tail");
  geometry.tail_normal = shape3(tail_normal, "tail_normal");
  geometry.side_axis = shape3(side_axis, "side_axis");
  geometry.beta = beta;
  AccOptions options;
  options.max_depth = max_depth;
  AngleAccumulation r{Array(n), Array(n), Array(n), Array(n), Array(n), Array(n), 0, 0, IntArray()};
  const AccOutputs out{r.bending.mutable_data(), r.phi.mutable_data(), r.phi_unwrapped.mutable_data(),
                       r.acc.mutable_data(), r.acc_ee.mutable_data(), r.acc_tool.mutable_data()};
  AccSummary summary;
  {
    py::gil_scoped_release release;
    summary = angleAccumulation(tool_poses.data(), anchors.data(), static_cast<std::size_t>(n), geometry, out,
                                options);
  }
  r.subdivisions = summary.subdivided_intervals;
  r.midpoints = summary.midpoints;
  r.unresolved_steps = intArray(summary.unresolved);
  return r;
}

SliderCandidateRequest candidateRequest(CollisionScene& scene, const std::string& slider_arm,
                                        const std::string& slider_object, const std::vector<std::string>& touch_links,
                                        const Array& tool_poses, const Array& all_arms, const Array& tail,
                                        const Array& tail_normal, const Array& anchor, const Array& placements,
                                        const Array& lifts, const Array& tcp_in_slider, const Array& slider_in_tcp,
                                        const Array& seed) {
  SliderCandidateRequest request;
  request.slider_in_tcp = poseArg(slider_in_tcp, "slider_in_tcp");
  request.slider_arm = slider_arm;
  request.slider_object = slider_object;
  request.touch_links = touch_links;
  request.tool_poses = poseStack(tool_poses, "tool_poses");
  const py::ssize_t n = static_cast<py::ssize_t>(request.tool_poses.size());
  const int total = scene.totalArmDof();
  requireShape(all_arms, {n, total}, "all_arms");
  for (py::ssize_t i = 0; i < n; ++i) request.all_arms.emplace_back(all_arms.data() + i * total, all_arms.data() + (i + 1) * total);
  request.tail = vec3(tail, "tail");
  request.tail_normal = vec3(tail_normal, "tail_normal");
  request.anchor = vec3(anchor, "anchor");
  request.tcp_in_slider = poseStack(tcp_in_slider, "tcp_in_slider");
  request.seed = jointCopy(seed, scene.model().arm(slider_arm).dof(), "seed");
  requireShape(placements, {-1, 3}, "placements");
  requireShape(lifts, {placements.shape(0)}, "lifts");
  for (py::ssize_t k = 0; k < placements.shape(0); ++k) {
    request.placements.push_back({Eigen::Vector3d(placements.data() + 3 * k), lifts.data()[k]});
  }
  return request;
}

SliderCandidateArrays candidateArrays(const SliderCandidates& c, int dof, const CableShapeOptions& cable) {
  const py::ssize_t n = static_cast<py::ssize_t>(c.positions.size());
  const py::ssize_t points = cablePointCount(cable);
  SliderCandidateArrays out{pointsArray(c.positions), poseStackArray(c.slider_poses), intArray(c.grasp),
                            rowsArray(c.q, dof), IntArray(n), intArray(c.placement),
                            Array({n, points, py::ssize_t(3)}), c.ik_calls, c.collision_checks};
  for (py::ssize_t i = 0; i < n; ++i) {
    out.verdict.mutable_data()[i] = static_cast<int>(c.verdict[i]);
    writePoints(c.cables[i], out.cables.mutable_data() + i * points * 3);
  }
  return out;
}

SliderCandidateArrays sliderCandidatesArg(CollisionScene& scene, const std::string& slider_arm,
                                          const std::string& slider_object,
                                          const std::vector<std::string>& touch_links, const Array& tool_poses,
                                          const Array& all_arms, const Array& tail, const Array& tail_normal,
                                          const Array& anchor, const Array& placements, const Array& lifts,
                                          double z_min, const Array& tcp_in_slider, const Array& slider_in_tcp,
                                          const Array& seed, const CableShapeOptions& cable, int max_attempts,
                                          int max_skip, double max_fold, const std::vector<std::string>& hang_clear_of,
                                          double hang_radius) {
  if (!(max_fold > 0.0)) throw py::value_error("max_fold: expected a positive angle (rad), got " + std::to_string(max_fold));
  if (max_attempts < 1) throw py::value_error("max_attempts: at least 1, got " + std::to_string(max_attempts));
  if (max_skip < 1) throw py::value_error("max_skip: at least 1 (1 tries every state), got " + std::to_string(max_skip));
  SliderCandidateRequest request =
      candidateRequest(scene, slider_arm, slider_object, touch_links, tool_poses, all_arms, tail, tail_normal,
                       anchor, placements, lifts, tcp_in_slider, slider_in_tcp, seed);
  request.z_min = z_min;
  request.cable = cable;
  request.ik.max_attempts = max_attempts;
  request.max_skip = max_skip;
  request.max_fold = max_fold;
  if (!hang_clear_of.empty() && !(hang_radius > 0.0)) {
    throw py::value_error("hang_radius: expected a positive distance with hang_clear_of, got " +
                          std::to_string(hang_radius));
  }
  for (const std::string& link : hang_clear_of) {
    const int index = scene.model().linkIndex(link);
    if (index < 0) throw py::value_error("hang_clear_of: no link named '" + link + "' in the robot model");
    request.hang_clear_of.push_back(index);
  }
  request.hang_radius = hang_radius;
  SliderCandidates c;
  {
    py::gil_scoped_release release;
    c = sliderCandidates(scene, request);
  }
  return candidateArrays(c, scene.model().arm(slider_arm).dof(), cable);
}

// (N, 3) tails and sliders, one anchor: f(tail_i, slider_i, anchor) per row.
template <typename PerRow>
void perRow(const Array& tails, const Array& sliders, const Array& anchor, PerRow per_row) {
  requireShape(tails, {-1, 3}, "tails");
  const py::ssize_t n = tails.shape(0);
  requireShape(sliders, {n, 3}, "sliders");
  const Eigen::Vector3d f = vec3(anchor, "anchor");
  for (py::ssize_t i = 0; i < n; ++i) {
    per_row(i, Eigen::Vector3d(tails.data() + 3 * i), Eigen::Vector3d(sliders.data() + 3 * i), f);
  }
}

void bindResults(py::module_& m) {
  py::class_<AngleAccumulation>(m, "AngleAccumulation", "A_cc of SPEC 4 over a state sequence.")
      .def_readonly("bending", &AngleAccumulation::bending)
      .def_readonly("phi", &AngleAccumulation::phi)
      .def_readonly("phi_unwrapped", &AngleAccumulation::phi_unwrapped)
      .def_readonly("acc", &AngleAccumulation::acc)
      .def_readonly("acc_ee", &AngleAccumulation::acc_ee)
      .def_readonly("acc_tool", &AngleAccumulation::acc_tool)
      .def_readonly("subdivisions", &AngleAccumulation::subdivisions)
      .def_readonly("midpoints", &AngleAccumulation::midpoints)
      .def_readonly("unresolved_steps", &AngleAccumulation::unresolved_steps)
      .def("__repr__", [](const AngleAccumulation& a) {
        return Repr("AngleAccumulation").integer("states", a.acc.size()).integer("subdivisions", a.subdivisions)
            .integer("midpoints", a.midpoints).integer("unresolved", a.unresolved_steps.size()).str();
      });
  py::class_<SliderCandidateArrays>(m, "SliderCandidates", "CMMS slider candidates along a path, one row a state.")
      .def_readonly("positions", &SliderCandidateArrays::positions)
      .def_readonly("slider_poses", &SliderCandidateArrays::slider_poses)
      .def_readonly("grasp", &SliderCandidateArrays::grasp)
      .def_readonly("q", &SliderCandidateArrays::q)
      .def_readonly("verdict", &SliderCandidateArrays::verdict, "int(Verdict.x) per state")
      .def_readonly("placement", &SliderCandidateArrays::placement)
      .def_readonly("cables", &SliderCandidateArrays::cables)
      .def_readonly("ik_calls", &SliderCandidateArrays::ik_calls)
      .def_readonly("collision_checks", &SliderCandidateArrays::collision_checks)
      .def("__repr__", [](const SliderCandidateArrays& c) {
        long kept = 0;
        for (py::ssize_t i = 0; i < c.verdict.size(); ++i) kept += c.verdict.data()[i] == 0;
        return Repr("SliderCandidates").integer("states", c.verdict.size()).integer("kept", kept)
            .integer("ik_calls", c.ik_calls).integer("collision_checks", c.collision_checks).str();
      });
  py::class_<CableShapeOptions>(m, "CableShapeOptions")
      .def(py::init([](bool fixed_end, bool catenary, double length, double floor_z, int slack_points) {
             if (slack_points < 2) throw py::value_error("slack_points: at least 2, got " + std::to_string(slack_points));
             if (!(length > 0.0) || !std::isfinite(length)) throw py::value_error("length: must be positive and finite");
             return CableShapeOptions{fixed_end, catenary, length, floor_z, slack_points};
           }), py::arg("fixed_end") = false, py::arg("catenary") = true, py::arg("length") = 1.5,
           py::arg("floor_z") = -1e9, py::arg("slack_points") = 12)
      .def_readonly("fixed_end", &CableShapeOptions::fixed_end)
      .def_readonly("catenary", &CableShapeOptions::catenary)
      .def_readonly("length", &CableShapeOptions::length)
      .def_readonly("floor_z", &CableShapeOptions::floor_z)
      .def_readonly("slack_points", &CableShapeOptions::slack_points)
      .def("__repr__", [](const CableShapeOptions& o) {
        return Repr("CableShapeOptions").flag("fixed_end", o.fixed_end).flag("catenary", o.catenary)
            .number("length", o.length).number("floor_z", o.floor_z).integer("slack_points", o.slack_points).str();
      });
}

void bindAcc(py::module_& m) {
  m.def("angle_accumulation", &angleAccumulationArg, py::arg("tool_poses"), py::arg("anchors"), py::arg("tail"),
        py::arg("tail_normal"), py::arg("side_axis"), py::arg("beta"), py::arg("max_depth") = 12,
        "A_cc of SPEC 4 over a state sequence: (N,4,4) tool poses, (N,3) anchors.");
  m.def("side_axis", [](const Array& hand_point, const Array& tail, const Array& tail_normal, double min_offset) {
    return sideAxis(shape3(hand_point, "hand_point"), shape3(tail, "tail"), shape3(tail_normal, "tail_normal"),
                    min_offset);
  }, py::arg("hand_point"), py::arg("tail"), py::arg("tail_normal"), py::arg("min_offset") = 1e-9);
  m.def("grasp_angle", [](const Array& points, const Array& tail, const Array& tail_normal) {
    requireShape(points, {-1, 3}, "points");
    return graspAngle(points.data(), static_cast<std::size_t>(points.shape(0)), shape3(tail, "tail"),
                      shape3(tail_normal, "tail_normal"));
  }, py::arg("points"), py::arg("tail"), py::arg("tail_normal"));
  m.attr("MIN_GRASP_ANGLE") = kMinGraspAngle;
}

// (N, 3) points, one per row.
std::vector<Eigen::Vector3d> pointRows(const Array& a, const std::string& what) {
  if (a.ndim() != 2 || a.shape(1) != 3) throw py::value_error(what + ": expected an (N, 3) array");
  std::vector<Eigen::Vector3d> out;
  for (py::ssize_t i = 0; i < a.shape(0); ++i) out.emplace_back(a.at(i, 0), a.at(i, 1), a.at(i, 2));
  return out;
}

void bindCableShape(py::module_& m) {
  m.def("catenary", [](const Array& from, const Array& to, double length, int points, double floor_z) {
    return pointsArray(catenary(vec3(from, "from"), vec3(to, "to"), length, points, floor_z));
  }, py::arg("start"), py::arg("end"), py::arg("length"), py::arg("points"), py::arg("floor_z") = -1e9);
  m.def("cables_through_slider", [](const Array& tails, const Array& sliders, const Array& anchor,
                                    const CableShapeOptions& options) {
    const py::ssize_t points = cablePointCount(options);
    Array out({tails.ndim() == 2 ? tails.shape(0) : py::ssize_t(0), points, py::ssize_t(3)});
    perRow(tails, sliders, anchor, [&](py::ssize_t i, const Eigen::Vector3d& t, const Eigen::Vector3d& s,
                                       const Eigen::Vector3d& f) {
      writePoints(cableThroughSlider(t, s, f, options), out.mutable_data() + i * points * 3);
    });
    return out;
  }, py::arg("tails"), py::arg("sliders"), py::arg("anchor"), py::arg("options"));
  m.def("cables_reach", [](const Array& tails, const Array& sliders, const Array& anchor,
                           const CableShapeOptions& options) {
    BoolArray out(tails.ndim() == 2 ? tails.shape(0) : py::ssize_t(0));
    perRow(tails, sliders, anchor, [&](py::ssize_t i, const Eigen::Vector3d& t, const Eigen::Vector3d& s,
                                       const Eigen::Vector3d& f) { out.mutable_data()[i] = cableReaches(t, s, f, options); });
    return out;
  }, py::arg("tails"), py::arg("sliders"), py::arg("anchor"), py::arg("options"),
     "Per state, whether the cable runs T -> S -> anchor at all (always with a balancer).");
  m.def("lay_cable", [](const Array& tails, const Array& sliders, const Array& exits, const Array& lying,
                        double length, double floor_z, double exit_length, double tail_slack, int points) {
    const auto t = pointRows(tails, "tails"), s = pointRows(sliders, "sliders"), e = pointRows(exits, "exits");
    const auto l = pointRows(lying, "lying");
    LaidCableOptions options{floor_z, exit_length, tail_slack, points};
    std::vector<std::vector<Eigen::Vector3d>> laid;
    {
      py::gil_scoped_release release;
      laid = layCable(t, s, e, l, length, options);
    }
    const py::ssize_t n = static_cast<py::ssize_t>(laid.size()), k = points + 1;
    Array out({n, k, py::ssize_t(3)});
    for (py::ssize_t i = 0; i < n; ++i) writePoints(laid[static_cast<size_t>(i)], out.mutable_data() + i * k * 3);
    return out;
  }, py::arg("tails"), py::arg("sliders"), py::arg("exits"), py::arg("lying"), py::arg("length"),
     py::arg("floor_z"), py::arg("exit_length") = 0.03, py::arg("tail_slack") = 0.03, py::arg("points") = 60,
     "The fixed-end cable T -> S -> F laid along a whole motion (slack_model laid): (N, points + 1, 3).");
}

void bindRope(py::module_& m) {
  py::class_<RopeOptions>(m, "RopeOptions", "How the rope model carries a fixed-end cable (slack_model rope).")
      .def(py::init<>())
      .def_readwrite("state_seconds", &RopeOptions::state_seconds)
      .def_readwrite("substeps", &RopeOptions::substeps)
      .def_readwrite("iterations", &RopeOptions::iterations)
      .def_readwrite("settle_seconds", &RopeOptions::settle_seconds)
      .def_readwrite("linear_density", &RopeOptions::linear_density)
      .def_readwrite("slider_mass", &RopeOptions::slider_mass)
      .def_readwrite("radius", &RopeOptions::radius)
      .def_readwrite("friction", &RopeOptions::friction)
      .def_readwrite("bore_clearance", &RopeOptions::bore_clearance)
      .def_readwrite("ring_tube", &RopeOptions::ring_tube)
      .def_readwrite("table_gap", &RopeOptions::table_gap)
      .def_readwrite("damping", &RopeOptions::damping);
  m.def("carry_rope", [](const Array& layout, double segment, const Array& tails, const Array& slider_poses,
                         const IntArray& slider_modes, const Array& box_poses, const Array& box_halves,
                         const RopeOptions& options) {
    RopeMotion motion;
    motion.tails = pointRows(tails, "tails");
    const auto n = static_cast<py::ssize_t>(motion.tails.size());
    motion.sliders = poseStack(slider_poses, "slider_poses", n);
    if (slider_modes.ndim() != 1 || slider_modes.shape(0) != n) {
      throw py::value_error("slider_modes: expected (" + std::to_string(n) + ",), one per state");
    }
    for (py::ssize_t i = 0; i < n; ++i) {
      const int mode = slider_modes.at(i);
      if (mode < 0 || mode > 2) {
        throw py::value_error("slider_modes[" + std::to_string(i) + "]: expected 0 (none), 1 (bore) or 2 (clamped), got " +
                              std::to_string(mode));
      }
      motion.slider_modes.push_back(static_cast<RopeSlider>(mode));
    }
    const auto poses = poseStack(box_poses, "box_poses");
    const auto halves = pointRows(box_halves, "box_halves");
    if (halves.size() != poses.size()) throw py::value_error("box_poses, box_halves: expected one of each per box");
    std::vector<RopeBox> boxes;
    for (size_t b = 0; b < poses.size(); ++b) boxes.push_back({poses[b], halves[b]});
    const auto path = pointRows(layout, "layout");
    RopeResult carried;
    {
      py::gil_scoped_release release;
      carried = carryRope(path, segment, motion, boxes, options);
    }
    const py::ssize_t k = static_cast<py::ssize_t>(carried.points.front().size());
    Array points({n, k, py::ssize_t(3)});
    IntArray clamped(n);
    for (py::ssize_t i = 0; i < n; ++i) {
      writePoints(carried.points[static_cast<size_t>(i)], points.mutable_data() + i * k * 3);
      clamped.mutable_data()[i] = carried.clamped_link[static_cast<size_t>(i)];
    }
    return py::make_tuple(points, clamped);
  }, py::arg("layout"), py::arg("segment"), py::arg("tails"), py::arg("slider_poses"), py::arg("slider_modes"),
     py::arg("box_poses"), py::arg("box_halves"), py::arg("options"),
     "The fixed-end cable carried through a whole motion as a rope (slack_model rope): (points (N, K, 3) from T "
     "to F, clamped_link (N,): the link a let-go slider grips, -1 where none does).");
}

}  // namespace

void bindCable(py::module_& m) {
  py::register_exception<TailAxisError>(m, "TailAxisError", PyExc_ValueError);
  bindResults(m);
  bindAcc(m);
  bindCableShape(m);
  m.def("slider_candidates", &sliderCandidatesArg, py::arg("scene"), py::arg("slider_arm"), py::arg("slider_object"),
        py::arg("touch_links"), py::arg("tool_poses"), py::arg("all_arms"), py::arg("tail"), py::arg("tail_normal"),
        py::arg("anchor"), py::arg("placements"), py::arg("lifts"), py::arg("z_min"), py::arg("tcp_in_slider"),
        py::arg("slider_in_tcp"), py::arg("seed"), py::arg("cable"), py::arg("max_attempts") = 20,
        py::arg("max_skip") = 16, py::arg("max_fold") = SliderCandidateRequest().max_fold,
        py::arg("hang_clear_of") = std::vector<std::string>{}, py::arg("hang_radius") = 0.0);
  bindRope(m);
}

}  // namespace tetherplan::bindings
