// collision/: shapes (from dicts), the collision scene and its queries.
#include <map>
#include <string>
#include <vector>

#include <pybind11/stl.h>

#include "bindings.hpp"
#include "tetherplan/collision/scene.hpp"
#include "tetherplan/collision/shape.hpp"

namespace tetherplan::bindings {

namespace {

// check_path: every state of a path checked in one call.
struct PathCheck {
  BoolArray valid;   // (N,)
  py::list collisions;  // per state, the colliding (a, b) name pairs; empty where valid
};

// robot_contact_counts: how often each robot link pair touched over the states.
struct ContactCounts {
  py::list pairs;   // (a, b) name pairs, sorted
  IntArray counts;  // states in which each pair touched
  long states = 0;  // states sampled
};

Shape meshFromDict(const py::dict& d, const std::string& kind, const std::string& what) {
  const Array vertices = d["vertices"].cast<Array>();
  const IntArray triangles = d["triangles"].cast<IntArray>();
  requireShape(vertices, {-1, 3}, what + ": mesh vertices");
  if (triangles.ndim() != 2 || triangles.shape(1) != 3) {
    throw std::invalid_argument(what + ": mesh triangles must have shape (M, 3)");
  }
  std::vector<Eigen::Vector3d> vs(vertices.shape(0));
  for (py::ssize_t i = 0; i < vertices.shape(0); ++i) vs[i] = Eigen::Vector3d(vertices.data() + 3 * i);
  std::vector<Eigen::Vector3i> ts(triangles.shape(0));
  for (py::ssize_t i = 0; i < triangles.shape(0); ++i) ts[i] = Eigen::Vector3i(triangles.data() + 3 * i);
  return kind == "mesh" ? Shape::mesh(std::move(vs), std::move(ts)) : Shape::convex(std::move(vs), std::move(ts));
}

// {"kind": box|cylinder|sphere|capsule|mesh|convex, "dims": [...], "vertices", "triangles"}
Shape shapeFromDict(const py::dict& d, const std::string& what) {
  if (!d.contains("kind")) throw std::invalid_argument(what + ": shape needs a 'kind'");
  const std::string kind = d["kind"].cast<std::string>();
  Eigen::Vector3d dims = Eigen::Vector3d::Zero();
  if (d.contains("dims")) {
    const std::vector<double> v = d["dims"].cast<std::vector<double>>();
    for (size_t i = 0; i < std::min<size_t>(3, v.size()); ++i) dims[i] = v[i];
  }
  if (kind == "box") return Shape::box(dims);
  if (kind == "cylinder") return Shape::cylinder(dims[0], dims[1]);
  if (kind == "sphere") return Shape::sphere(dims[0]);
  if (kind == "capsule") return Shape::capsule(dims[0], dims[1]);
  if (kind == "mesh" || kind == "convex") return meshFromDict(d, kind, what);
  throw std::invalid_argument(what + ": unknown shape kind '" + kind +
                              "' (expected box, cylinder, sphere, capsule, mesh or convex)");
}

// Shapes and their offsets, one each: "<what>[i]".
void shapeGroup(const py::list& shapes, const py::list& offsets, const std::string& what,
                std::vector<Shape>& out_shapes, std::vector<Eigen::Isometry3d>& out_offsets) {
  for (size_t i = 0; i < shapes.size(); ++i) {
    out_shapes.push_back(shapeFromDict(shapes[i].cast<py::dict>(), "shapes_" + what + "[" + std::to_string(i) + "]"));
    out_offsets.push_back(poseArg(offsets[i].cast<Array>(), "offsets_" + what + "[" + std::to_string(i) + "]"));
  }
  if (shapes.size() != offsets.size()) throw std::invalid_argument("groups_collide: one offset per shape");
}

CablePolyline cableArg(const py::object& cable, Array& storage) {
  CablePolyline out;
  if (cable.is_none()) return out;
  storage = cable.cast<Array>();
  requireShape(storage, {-1, 3}, "cable");
  if (storage.shape(0) < 2) throw std::invalid_argument("cable needs at least 2 points");
  out.points = storage.data();
  out.count = static_cast<int>(storage.shape(0));
  return out;
}

py::tuple pairTuple(const NamePair& p) { return py::make_tuple(p.first, p.second); }

py::list pairList(const std::vector<NamePair>& pairs) {
  py::list out;
  for (const NamePair& p : pairs) out.append(pairTuple(p));
  return out;
}

BoolArray groupsCollideArg(const py::list& shapes_a, const py::list& offsets_a, const py::list& shapes_b,
                           const py::list& offsets_b, const Array& poses) {
  std::vector<Shape> sa, sb;
  std::vector<Eigen::Isometry3d> oa, ob;
  shapeGroup(shapes_a, offsets_a, "a", sa, oa);
  shapeGroup(shapes_b, offsets_b, "b", sb, ob);
  const std::vector<Eigen::Isometry3d> relative = poseStack(poses, "poses");
  BoolArray out(static_cast<py::ssize_t>(relative.size()));
  bool* o = out.mutable_data();
  {
    py::gil_scoped_release release;
    const std::vector<bool> hits = groupsCollide(sa, oa, sb, ob, relative);
    for (size_t i = 0; i < hits.size(); ++i) o[i] = hits[i];
  }
  return out;
}

PathCheck checkPath(CollisionScene& self, const Array& qs, const py::object& cables) {
  const int n = self.totalArmDof();
  requireShape(qs, {-1, n}, "qs");
  const py::ssize_t count = qs.shape(0);
  Array cable_storage;
  int k = 0;
  if (!cables.is_none()) {
    cable_storage = cables.cast<Array>();
    requireShape(cable_storage, {count, -1, 3}, "cables");
    k = static_cast<int>(cable_storage.shape(1));
    if (k < 2) throw std::invalid_argument("cables need at least 2 points per state");
  }
  const double* q = jointRows(qs, n, "qs");
  std::vector<CablePolyline> polylines;
  for (py::ssize_t i = 0; k && i < count; ++i) {
    polylines.push_back(CablePolyline{cable_storage.data() + static_cast<py::ssize_t>(3) * k * i, k});
  }
  PathContacts contacts;
  {
    py::gil_scoped_release release;
    // One full pass per state gives both answers: valid when no pair collides.
    contacts = self.contactsAlong(q, static_cast<int>(count), k ? polylines.data() : nullptr);
  }
  // One (a, b) tuple per distinct pair, shared by every state it appears
  // in: a long path then costs one list per state, not a tuple per contact.
  std::vector<py::tuple> tuples;
  for (const NamePair& p : contacts.pairs) tuples.push_back(pairTuple(p));
  PathCheck out{BoolArray(count), py::list()};
  bool* ok = out.valid.mutable_data();
  for (py::ssize_t i = 0; i < count; ++i) {
    const std::vector<int>& state = contacts.states[i];
    ok[i] = state.empty();
    py::list list(state.size());
    for (size_t m = 0; m < state.size(); ++m) list[m] = tuples[state[m]];
    out.collisions.append(std::move(list));
  }
  return out;
}

ContactCounts robotContactCounts(CollisionScene& self, const Array& qs) {
  const int n = self.totalArmDof();
  const double* q = jointRows(qs, n, "qs");
  std::map<NamePair, int> counts;
  {
    py::gil_scoped_release release;
    for (py::ssize_t i = 0; i < qs.shape(0); ++i) {
      for (const NamePair& p : self.allRobotContacts(q + n * i)) ++counts[p];
    }
  }
  ContactCounts out{py::list(), IntArray(static_cast<py::ssize_t>(counts.size())), static_cast<long>(qs.shape(0))};
  int* c = out.counts.mutable_data();
  for (const auto& [pair, count] : counts) {
    out.pairs.append(pairTuple(pair));
    *c++ = count;
  }
  return out;
}

// is_valid, collisions and distance: one state, optionally with a cable.
template <typename Query>
auto oneState(CollisionScene& self, const Array& q, const py::object& cable, Query query) {
  Array storage;
  const double* qp = jointVector(q, self.totalArmDof(), "q");
  const CablePolyline c = cableArg(cable, storage);
  py::gil_scoped_release release;
  return query(qp, c);
}

void bindResults(py::module_& m) {
  py::class_<DistanceAnswer>(m, "Distance", "The closest pair of a query (0 and in_collision when touching).")
      .def_readonly("distance", &DistanceAnswer::distance)
      .def_readonly("in_collision", &DistanceAnswer::in_collision)
      .def_property_readonly("pair", [](const DistanceAnswer& d) { return pairTuple(d.pair); })
      .def_property_readonly("point_a", [](const DistanceAnswer& d) { return pointArray(d.point_a); },
                             "on pair[0], world frame")
      .def_property_readonly("point_b", [](const DistanceAnswer& d) { return pointArray(d.point_b); },
                             "on pair[1], world frame")
      .def("__repr__", [](const DistanceAnswer& d) {
        return Repr("Distance").number("distance", d.distance).flag("in_collision", d.in_collision)
            .field("pair", py::repr(pairTuple(d.pair)).cast<std::string>()).str();
      });
  py::class_<PathCheck>(m, "PathCheck", "Every state of a path checked in one call.")
      .def_readonly("valid", &PathCheck::valid)
      .def_readonly("collisions", &PathCheck::collisions)
      .def("__repr__", [](const PathCheck& p) {
        return Repr("PathCheck").integer("states", p.valid.size())
            .integer("invalid", p.valid.size() - py::int_(py::array(p.valid).attr("sum")()).cast<long>()).str();
      });
  py::class_<ContactCounts>(m, "ContactCounts", "How often each robot link pair touched over sampled states.")
      .def_readonly("pairs", &ContactCounts::pairs)
      .def_readonly("counts", &ContactCounts::counts)
      .def_readonly("states", &ContactCounts::states)
      .def("__repr__", [](const ContactCounts& c) {
        return Repr("ContactCounts").integer("pairs", py::len(c.pairs)).integer("states", c.states).str();
      });
}

void bindGeometry(py::class_<CollisionScene>& c) {
  c.def(py::init<const RobotModel&>(), py::arg("model"))
      .def_property_readonly("total_arm_dof", &CollisionScene::totalArmDof)
      .def("add_link_shape", [](CollisionScene& self, const std::string& link, const py::dict& shape,
                                const Array& offset) {
        self.addLinkShape(link, shapeFromDict(shape, "link " + link), poseArg(offset, "offset"));
      })
      .def("allow_collision", &CollisionScene::allowCollision)
      .def("disallow_collision", &CollisionScene::disallowCollision)
      .def("is_allowed", &CollisionScene::isAllowed)
      .def("allowed_pairs", [](const CollisionScene& self) { return pairList(self.allowedPairs()); })
      .def("add_object", [](CollisionScene& self, const std::string& name, const py::list& shapes,
                            const py::list& offsets, const Array& pose) {
        std::vector<Shape> ss;
        std::vector<Eigen::Isometry3d> os;
        for (size_t i = 0; i < shapes.size(); ++i) ss.push_back(shapeFromDict(shapes[i].cast<py::dict>(), "object " + name));
        for (size_t i = 0; i < offsets.size(); ++i) {
          os.push_back(poseArg(offsets[i].cast<Array>(), "offsets[" + std::to_string(i) + "]"));
        }
        self.addObject(name, ss, os, poseArg(pose, "pose"));
      })
      .def("set_object_pose", [](CollisionScene& self, const std::string& name, const Array& pose) {
        self.setObjectPose(name, poseArg(pose, "pose"));
      })
      .def("attach_object", [](CollisionScene& self, const std::string& name, const std::string& arm,
                               const Array& object_in_tcp, const std::vector<std::string>& touch) {
        self.attachObject(name, arm, poseArg(object_in_tcp, "object_in_tcp"), touch);
      })
      .def("detach_object", [](CollisionScene& self, const std::string& name, const Array& arm_q) {
        self.detachObject(name, jointVector(arm_q, self.totalArmDof(), "q"));
      })
      .def("remove_object", &CollisionScene::removeObject)
      .def("object_names", &CollisionScene::objectNames)
      .def("link_names_with_geometry", &CollisionScene::linkNamesWithGeometry)
      .def("joint_pair_maps", [](CollisionScene& self) {
        py::list out;
        for (const auto& m : self.jointPairMaps()) {
          py::dict d;
          d["links"] = py::make_tuple(m.upper, m.lower);
          d["points"] = m.points;
          d["worst_loss"] = m.worst_loss;
          out.append(d);
        }
        return out;
      })
      .def("set_cable_options", &CollisionScene::setCableOptions, py::arg("radius"), py::arg("tail_trim"),
           py::arg("ignore"), py::arg("robot_margin") = 0.0);
}

void bindQueries(py::class_<CollisionScene>& c) {
  c.def_property_readonly("check_count", &CollisionScene::checkCount)
      .def_property_readonly("narrow_phase_count", &CollisionScene::narrowPhaseCount)
      .def_property("threads", &CollisionScene::threads, &CollisionScene::setThreads)
      .def("is_valid", [](CollisionScene& self, const Array& q, const py::object& cable) {
        return oneState(self, q, cable, [&](const double* qp, const CablePolyline& c) { return self.isValid(qp, c); });
      }, py::arg("q"), py::arg("cable") = py::none())
      .def("collisions", [](CollisionScene& self, const Array& q, const py::object& cable) {
        const std::vector<NamePair> pairs = oneState(self, q, cable, [&](const double* qp, const CablePolyline& c) {
          return self.collisions(qp, c);
        });
        return pairList(pairs);
      }, py::arg("q"), py::arg("cable") = py::none())
      .def("distance", [](CollisionScene& self, const Array& q, const py::object& cable) {
        return oneState(self, q, cable, [&](const double* qp, const CablePolyline& c) { return self.distance(qp, c); });
      }, py::arg("q"), py::arg("cable") = py::none())
      .def("free_steps_moving", [](CollisionScene& self, const Array& q, const std::string& arm, const Array& step,
                                   int cap) {
        const double* qp = jointVector(q, self.totalArmDof(), "q");
        const int dof = self.model().arm(arm).dof();
        const double* sp = jointVector(step, dof, "step");
        py::gil_scoped_release release;
        return self.freeStepsMoving(qp, arm, sp, cap);
      }, py::arg("q"), py::arg("arm"), py::arg("step"), py::arg("cap"),
         "-1 when q collides; else how many steps of `step` (per joint of `arm`) from q are proved valid, "
         "at most cap (no cable)")
      .def("check_path", &checkPath, py::arg("qs"), py::arg("cables") = py::none())
      .def("robot_contact_counts", &robotContactCounts, py::arg("qs"))
      .def("__repr__", [](const CollisionScene& self) {
        return Repr("CollisionScene").integer("total_arm_dof", self.totalArmDof())
            .integer("objects", self.objectNames().size()).str();
      });
}

}  // namespace

void bindCollision(py::module_& m) {
  bindResults(m);
  m.def("shape_distance", [](const py::dict& a, const Array& pose_a, const py::dict& b, const Array& pose_b) {
    return shapeDistance(shapeFromDict(a, "a"), poseArg(pose_a, "pose_a"), shapeFromDict(b, "b"),
                         poseArg(pose_b, "pose_b"));
  }, py::arg("a"), py::arg("pose_a"), py::arg("b"), py::arg("pose_b"), "Distance of two posed shape dicts.");
  // Rigid group A (shapes at offsets in its frame) against group B, for N
  // relative poses of A in B's frame: one call per candidate list (grasp
  // generation checks every candidate gripper pose against the object).
  m.def("groups_collide", &groupsCollideArg, py::arg("shapes_a"), py::arg("offsets_a"), py::arg("shapes_b"),
        py::arg("offsets_b"), py::arg("poses"));
  py::class_<CollisionScene> scene(m, "CollisionScene");
  bindGeometry(scene);
  bindQueries(scene);
}

}  // namespace tetherplan::bindings
