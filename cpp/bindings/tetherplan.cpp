// The only translation unit that knows about Python: numpy in and out, the
// GIL released in batch calls, C++ exceptions turned into ValueError.
#include <chrono>
#include <cmath>
#include <string>
#include <map>
#include <vector>

#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include "tetherplan/cable/angle_accumulation.hpp"
#include "tetherplan/cable/cable_shape.hpp"
#include "tetherplan/cable/cmms_candidates.hpp"
#include "tetherplan/collision/scene.hpp"
#include "tetherplan/model/ik_solver.hpp"
#include "tetherplan/planning/plan_arm.hpp"
#include "tetherplan/util/rng.hpp"
#include "tetherplan/planning/timed_bridge.hpp"
#include "tetherplan/model/robot_model.hpp"

namespace py = pybind11;
using namespace tetherplan;

namespace {

using Array = py::array_t<double, py::array::c_style | py::array::forcecast>;

// Rejects what would silently poison a solve: NaN/inf entries, a rotation
// that is not orthonormal with det +1, or a bottom row other than 0 0 0 1.
Eigen::Isometry3d rigidFromRowMajor(const double* m, const std::string& what) {
  for (int i = 0; i < 16; ++i) {
    if (!std::isfinite(m[i])) throw std::invalid_argument(what + " contains NaN or inf");
  }
  Eigen::Matrix4d mat = Eigen::Map<const Eigen::Matrix<double, 4, 4, Eigen::RowMajor>>(m);
  if (std::abs(mat(3, 0)) > 1e-9 || std::abs(mat(3, 1)) > 1e-9 || std::abs(mat(3, 2)) > 1e-9 ||
      std::abs(mat(3, 3) - 1.0) > 1e-9) {
    throw std::invalid_argument(what + " is not a rigid transform: bottom row must be 0 0 0 1");
  }
  const Eigen::Matrix3d r = mat.topLeftCorner<3, 3>();
  const double orth = (r.transpose() * r - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  if (orth > 1e-6 || r.determinant() < 0.0) {
    throw std::invalid_argument(what + " is not a rigid transform: its rotation is not "
                                       "orthonormal with determinant +1");
  }
  Eigen::Isometry3d out = Eigen::Isometry3d::Identity();
  out.linear() = r;
  out.translation() = mat.topRightCorner<3, 1>();
  return out;
}

// Points one after another as x, y, z (a (K, 3) block of an array).
void writePoints(const std::vector<Eigen::Vector3d>& points, double* out) {
  for (const Eigen::Vector3d& p : points) {
    for (int j = 0; j < 3; ++j) *out++ = p[j];
  }
}

void writeRowMajor(const Eigen::Isometry3d& pose, double* out) {
  Eigen::Map<Eigen::Matrix<double, 4, 4, Eigen::RowMajor>> target(out);
  target = pose.matrix();
}

const double* jointVector(const Array& q, int dof, const std::string& what) {
  if (q.ndim() != 1 || q.shape(0) != dof) {
    throw std::invalid_argument(what + " must have shape (" + std::to_string(dof) + ",)");
  }
  for (int j = 0; j < dof; ++j) {
    if (!std::isfinite(q.data()[j])) throw std::invalid_argument(what + " contains NaN or inf");
  }
  return q.data();
}

void requireShape(const Array& a, std::vector<py::ssize_t> shape, const std::string& what) {
  bool ok = a.ndim() == static_cast<py::ssize_t>(shape.size());
  for (size_t i = 0; ok && i < shape.size(); ++i) ok = shape[i] < 0 || a.shape(i) == shape[i];
  if (!ok) {
    std::string want = "(";
    for (size_t i = 0; i < shape.size(); ++i) {
      want += (i ? ", " : "") + (shape[i] < 0 ? std::string("N") : std::to_string(shape[i]));
    }
    throw std::invalid_argument(what + " must have shape " + want + (shape.size() == 1 ? ",)" : ")"));
  }
}

IkOptions makeOptions(int max_attempts, int max_iterations, double position_tolerance,
                      double rotation_tolerance, double time_limit) {
  IkOptions o;
  if (max_attempts < 1) throw std::invalid_argument("max_attempts must be at least 1");
  if (max_iterations < 1) throw std::invalid_argument("max_iterations must be at least 1");
  if (!(position_tolerance > 0.0) || !(rotation_tolerance > 0.0)) {
    throw std::invalid_argument("tolerances must be positive");
  }
  if (!(time_limit >= 0.0)) throw std::invalid_argument("time_limit must be >= 0");
  o.max_attempts = max_attempts;
  o.max_iterations = max_iterations;
  o.position_tolerance = position_tolerance;
  o.rotation_tolerance = rotation_tolerance;
  o.time_limit = time_limit;
  return o;
}

Array toArray(const ArmVector& q) {
  Array out(q.size());
  for (int j = 0; j < q.size(); ++j) out.mutable_data()[j] = q[j];
  return out;
}

py::dict ikInfo(const IkResult& r) {
  py::dict info;
  info["success"] = r.success;
  info["attempts"] = r.attempts;
  info["iterations"] = r.iterations;
  info["position_error"] = r.position_error;
  info["rotation_error"] = r.rotation_error;
  return info;
}

using Solver = IkResult (*)(const ArmChain&, const Eigen::Isometry3d&, const double*, uint64_t,
                            const IkOptions&);

py::tuple ikOne(const RobotModel& model, const std::string& arm_name, const Array& pose,
                const py::object& seed, uint64_t rng_seed, const IkOptions& options,
                Solver solver) {
  const ArmChain& arm = model.arm(arm_name);
  requireShape(pose, {4, 4}, "pose");
  const Eigen::Isometry3d target = rigidFromRowMajor(pose.data(), "pose");
  Array seed_array;
  const double* seed_ptr = nullptr;
  if (!seed.is_none()) {
    seed_array = seed.cast<Array>();
    seed_ptr = jointVector(seed_array, arm.dof(), "seed");
  }
  IkResult result;
  {
    py::gil_scoped_release release;
    result = solver(arm, target, seed_ptr, Rng::derive(rng_seed, 0), options);
  }
  py::object q = result.success ? py::object(toArray(result.q)) : py::object(py::none());
  return py::make_tuple(q, ikInfo(result));
}

// Solves every pose of a (N,4,4) stack; item i's random stream is seeded from
// (rng_seed, i), so a single ik() call matches row 0 of a batch.
// Returns (q, success, attempts, seconds per item) so that benchmarks can
// time each solve without Python's call overhead.
py::tuple ikMany(const RobotModel& model, const std::string& arm_name, const Array& poses,
                 const py::object& seeds, uint64_t rng_seed, const IkOptions& options,
                 Solver solver) {
  const ArmChain& arm = model.arm(arm_name);
  requireShape(poses, {-1, 4, 4}, "poses");
  const py::ssize_t count = poses.shape(0);
  const int n = arm.dof();
  Array seed_array;
  const double* seed_ptr = nullptr;
  bool one_seed = false;
  if (!seeds.is_none()) {
    seed_array = seeds.cast<Array>();
    if (seed_array.ndim() == 1) {
      jointVector(seed_array, n, "seeds");
      one_seed = true;
    } else {
      requireShape(seed_array, {count, n}, "seeds");
      for (py::ssize_t i = 0; i < count * n; ++i) {
        if (!std::isfinite(seed_array.data()[i])) {
          throw std::invalid_argument("seeds row " + std::to_string(i / n) + " contains NaN or inf");
        }
      }
    }
    seed_ptr = seed_array.data();
  }
  std::vector<Eigen::Isometry3d> targets(count);
  for (py::ssize_t i = 0; i < count; ++i) {
    targets[i] = rigidFromRowMajor(poses.data() + 16 * i, "poses[" + std::to_string(i) + "]");
  }
  Array q_out({count, static_cast<py::ssize_t>(n)});
  py::array_t<bool> ok({count});
  py::array_t<int> attempts({count});
  Array seconds({count});
  double* q_ptr = q_out.mutable_data();
  double* seconds_ptr = seconds.mutable_data();
  bool* ok_ptr = ok.mutable_data();
  int* attempts_ptr = attempts.mutable_data();
  {
    py::gil_scoped_release release;
    for (py::ssize_t i = 0; i < count; ++i) {
      const double* s = seed_ptr == nullptr ? nullptr : (one_seed ? seed_ptr : seed_ptr + i * n);
      const auto started = std::chrono::steady_clock::now();
      const IkResult r = solver(arm, targets[i], s, Rng::derive(rng_seed, i), options);
      seconds_ptr[i] = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
      ok_ptr[i] = r.success;
      attempts_ptr[i] = r.attempts;
      for (int j = 0; j < n; ++j) q_ptr[i * n + j] = r.success ? r.q[j] : NAN;
    }
  }
  return py::make_tuple(q_out, ok, attempts, seconds);
}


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
  if (kind == "mesh" || kind == "convex") {
    const Array vertices = d["vertices"].cast<Array>();
    const py::array_t<int, py::array::c_style | py::array::forcecast> triangles =
        d["triangles"].cast<py::array_t<int, py::array::c_style | py::array::forcecast>>();
    requireShape(vertices, {-1, 3}, what + ": mesh vertices");
    if (triangles.ndim() != 2 || triangles.shape(1) != 3) {
      throw std::invalid_argument(what + ": mesh triangles must have shape (M, 3)");
    }
    std::vector<Eigen::Vector3d> vs(vertices.shape(0));
    for (py::ssize_t i = 0; i < vertices.shape(0); ++i) {
      vs[i] = Eigen::Vector3d(vertices.data() + 3 * i);
    }
    std::vector<Eigen::Vector3i> ts(triangles.shape(0));
    for (py::ssize_t i = 0; i < triangles.shape(0); ++i) {
      ts[i] = Eigen::Vector3i(triangles.data() + 3 * i);
    }
    return kind == "mesh" ? Shape::mesh(std::move(vs), std::move(ts))
                          : Shape::convex(std::move(vs), std::move(ts));
  }
  throw std::invalid_argument(what + ": unknown shape kind '" + kind +
                              "' (expected box, cylinder, sphere, capsule, mesh or convex)");
}

Eigen::Isometry3d poseArg(const Array& a, const std::string& what) {
  requireShape(a, {4, 4}, what);
  return rigidFromRowMajor(a.data(), what);
}

const double* armsVector(const CollisionScene& scene, const Array& q, const std::string& what) {
  return jointVector(q, scene.totalArmDof(), what);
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

py::list pairList(const std::vector<NamePair>& pairs) {
  py::list out;
  for (const NamePair& p : pairs) out.append(py::make_tuple(p.first, p.second));
  return out;
}

}  // namespace

PYBIND11_MODULE(_core, m) {
  m.doc() = "tetherplan's compiled core: kinematics, IK (and later collision, planning).";
  py::register_exception<ModelError>(m, "ModelError", PyExc_ValueError);

  py::class_<RobotModel>(m, "RobotModel")
      .def_static("from_urdf_file", &RobotModel::fromUrdfFile, py::arg("path"))
      .def_static("from_urdf_string", &RobotModel::fromUrdfString, py::arg("xml"),
                  py::arg("source"))
      .def_property_readonly("name", &RobotModel::name)
      .def_property_readonly("root_link", &RobotModel::rootLink)
      .def("link_names", &RobotModel::linkNames)
      .def("movable_joint_names", &RobotModel::movableJointNames)
      .def("has_link", &RobotModel::hasLink)
      .def("joint_names", [](const RobotModel& self) {
        std::vector<std::string> names;
        for (const JointInfo& j : self.joints()) names.push_back(j.name);
        return names;
      })
      .def("joint_info", [](const RobotModel& self, const std::string& name) {
        const JointInfo& j = self.joint(name);
        py::dict d;
        d["name"] = j.name;
        d["parent_link"] = j.parent_link;
        d["child_link"] = j.child_link;
        d["movable"] = j.movable;
        d["continuous"] = j.continuous;
        d["prismatic"] = j.prismatic;
        d["lower"] = j.lower;
        d["upper"] = j.upper;
        return d;
      })
      .def("collision_elements", [](const RobotModel& self) {
        py::list out;
        for (const CollisionElement& e : self.collisionElements()) {
          py::dict d;
          static const char* kinds[] = {"box", "cylinder", "sphere", "mesh"};
          d["link"] = e.link;
          d["kind"] = kinds[static_cast<int>(e.kind)];
          d["dims"] = std::vector<double>{e.dims.x(), e.dims.y(), e.dims.z()};
          d["origin"] = Eigen::Matrix4d(e.origin.matrix());
          d["mesh_filename"] = e.mesh_filename;
          d["mesh_scale"] = std::vector<double>{e.mesh_scale.x(), e.mesh_scale.y(), e.mesh_scale.z()};
          out.append(d);
        }
        return out;
      })
      .def("parent_link", &RobotModel::parentLink)
      .def("arm_tip_link", &RobotModel::armTipLink)
      .def("set_joint_position", &RobotModel::setJointPosition)
      .def("joint_positions", [](const RobotModel& self) { return Eigen::VectorXd(self.jointPositions()); })
      .def("add_arm", [](RobotModel& self, const std::string& arm, const std::string& base,
                         const std::string& tip) { self.addArm(arm, base, tip); })
      .def("arm_names", &RobotModel::armNames)
      .def("arm_joint_names", [](const RobotModel& self, const std::string& arm) {
        return self.arm(arm).jointNames();
      })
      .def("arm_urdf_limits", [](const RobotModel& self, const std::string& arm) {
        const ArmChain& a = self.arm(arm);
        return py::make_tuple(a.urdfLower(), a.urdfUpper());
      })
      .def("arm_limits", [](const RobotModel& self, const std::string& arm) {
        const ArmChain& a = self.arm(arm);
        return py::make_tuple(Eigen::VectorXd(a.lower()), Eigen::VectorXd(a.upper()));
      })
      .def("set_planning_limits", [](RobotModel& self, const std::string& arm,
                                     const Eigen::VectorXd& lo, const Eigen::VectorXd& hi) {
        self.mutableArm(arm).setPlanningLimits(lo, hi);
      })
      .def("arm_base_pose", [](const RobotModel& self, const std::string& arm) {
        return Eigen::Matrix4d(self.arm(arm).basePose().matrix());
      })
      .def("link_pose", [](const RobotModel& self, const std::string& link) {
        return Eigen::Matrix4d(self.linkPose(link).matrix());
      })
      .def("fk", [](const RobotModel& self, const std::string& arm_name, const Array& q) {
        const ArmChain& arm = self.arm(arm_name);
        const double* qp = jointVector(q, arm.dof(), "q");
        Array out({4, 4});
        writeRowMajor(arm.fk(qp), out.mutable_data());
        return out;
      }, py::arg("arm"), py::arg("q"))
      .def("fk_batch", [](const RobotModel& self, const std::string& arm_name, const Array& qs) {
        const ArmChain& arm = self.arm(arm_name);
        const int n = arm.dof();
        requireShape(qs, {-1, n}, "qs");
        const py::ssize_t count = qs.shape(0);
        for (py::ssize_t i = 0; i < count * n; ++i) {
          if (!std::isfinite(qs.data()[i])) {
            throw std::invalid_argument("qs row " + std::to_string(i / n) + " contains NaN or inf");
          }
        }
        Array out({count, py::ssize_t(4), py::ssize_t(4)});
        double* o = out.mutable_data();
        const double* in = qs.data();
        {
          py::gil_scoped_release release;
          for (py::ssize_t i = 0; i < count; ++i) writeRowMajor(arm.fk(in + i * n), o + 16 * i);
        }
        return out;
      }, py::arg("arm"), py::arg("qs"))
      .def("jacobian", [](const RobotModel& self, const std::string& arm_name, const Array& q) {
        const ArmChain& arm = self.arm(arm_name);
        const double* qp = jointVector(q, arm.dof(), "q");
        Eigen::Isometry3d tip;
        ArmJacobian jac;
        arm.fkWithJacobian(qp, tip, jac);
        return Eigen::MatrixXd(jac);
      }, py::arg("arm"), py::arg("q"))
      .def("manipulability", [](const RobotModel& self, const std::string& arm_name,
                                const Array& q, bool penalized) {
        const ArmChain& arm = self.arm(arm_name);
        const double* qp = jointVector(q, arm.dof(), "q");
        return penalized ? arm.penalizedManipulability(qp) : arm.manipulability(qp);
      }, py::arg("arm"), py::arg("q"), py::arg("penalized") = false)
      .def("manipulability_batch", [](const RobotModel& self, const std::string& arm_name, const Array& qs,
                                      bool penalized) {
        const ArmChain& arm = self.arm(arm_name);
        const int dof = arm.dof();
        requireShape(qs, {-1, dof}, "qs");
        const py::ssize_t n = qs.shape(0);
        for (py::ssize_t i = 0; i < n * dof; ++i)
          if (!std::isfinite(qs.data()[i])) throw std::invalid_argument("qs: NaN or inf in row " + std::to_string(i / dof));
        Array out({n});
        const double* q = qs.data();
        double* m = out.mutable_data();
        {
          py::gil_scoped_release release;
          for (py::ssize_t i = 0; i < n; ++i)
            m[i] = penalized ? arm.penalizedManipulability(q + i * dof) : arm.manipulability(q + i * dof);
        }
        return out;
      }, py::arg("arm"), py::arg("qs"), py::arg("penalized") = false)
      .def("link_poses", [](const RobotModel& self, const Array& q_full) {
        const int n = static_cast<int>(self.movableJointNames().size());
        const double* qp = jointVector(q_full, n, "q_full");
        std::vector<Eigen::Isometry3d> poses;
        self.linkPoses(Eigen::Map<const Eigen::VectorXd>(qp, n), poses);
        Array out({static_cast<py::ssize_t>(poses.size()), py::ssize_t(4), py::ssize_t(4)});
        for (size_t i = 0; i < poses.size(); ++i) writeRowMajor(poses[i], out.mutable_data() + 16 * i);
        return out;
      }, py::arg("q_full"))
      .def("ik", [](const RobotModel& self, const std::string& arm, const Array& pose,
                    const py::object& seed, uint64_t rng_seed, int max_attempts,
                    int max_iterations, double pos_tol, double rot_tol, double time_limit) {
        return ikOne(self, arm, pose, seed, rng_seed,
                     makeOptions(max_attempts, max_iterations, pos_tol, rot_tol, time_limit),
                     &solveIk);
      }, py::arg("arm"), py::arg("pose"), py::arg("seed") = py::none(), py::arg("rng_seed") = 0,
         py::arg("max_attempts") = 100, py::arg("max_iterations") = 40,
         py::arg("position_tolerance") = 1e-5, py::arg("rotation_tolerance") = 1e-4,
         py::arg("time_limit") = 0.0)
      .def("ik_batch", [](const RobotModel& self, const std::string& arm, const Array& poses,
                          const py::object& seeds, uint64_t rng_seed, int max_attempts,
                          int max_iterations, double pos_tol, double rot_tol, double time_limit) {
        return ikMany(self, arm, poses, seeds, rng_seed,
                      makeOptions(max_attempts, max_iterations, pos_tol, rot_tol, time_limit),
                      &solveIk);
      }, py::arg("arm"), py::arg("poses"), py::arg("seeds") = py::none(), py::arg("rng_seed") = 0,
         py::arg("max_attempts") = 100, py::arg("max_iterations") = 40,
         py::arg("position_tolerance") = 1e-5, py::arg("rotation_tolerance") = 1e-4,
         py::arg("time_limit") = 0.0)
      .def("ik_batch_kdl_nr_jl", [](const RobotModel& self, const std::string& arm,
                                    const Array& poses, uint64_t rng_seed, int max_attempts,
                                    int max_iterations, double pos_tol, double rot_tol) {
        return ikMany(self, arm, poses, py::none(), rng_seed,
                      makeOptions(max_attempts, max_iterations, pos_tol, rot_tol, 0.0),
                      &solveIkKdlNrJl);
      }, py::arg("arm"), py::arg("poses"), py::arg("rng_seed") = 0, py::arg("max_attempts") = 100,
         py::arg("max_iterations") = 40, py::arg("position_tolerance") = 1e-5,
         py::arg("rotation_tolerance") = 1e-4);

  m.def("shape_distance", [](const py::dict& a, const Array& pose_a, const py::dict& b,
                             const Array& pose_b) {
    const DistanceAnswer d = shapeDistance(shapeFromDict(a, "a"), poseArg(pose_a, "pose_a"),
                                           shapeFromDict(b, "b"), poseArg(pose_b, "pose_b"));
    return py::make_tuple(d.distance, d.in_collision);
  }, py::arg("a"), py::arg("pose_a"), py::arg("b"), py::arg("pose_b"));

  // Rigid group A (shapes at offsets in its frame) against group B, for N
  // relative poses of A in B's frame: one call per candidate list (grasp
  // generation checks every candidate gripper pose against the object).
  m.def("groups_collide", [](const py::list& shapes_a, const py::list& offsets_a,
                             const py::list& shapes_b, const py::list& offsets_b,
                             const Array& poses) {
    std::vector<Shape> sa, sb;
    std::vector<Eigen::Isometry3d> oa, ob;
    for (size_t i = 0; i < shapes_a.size(); ++i) {
      sa.push_back(shapeFromDict(shapes_a[i].cast<py::dict>(), "shapes_a[" + std::to_string(i) + "]"));
      oa.push_back(poseArg(offsets_a[i].cast<Array>(), "offsets_a[" + std::to_string(i) + "]"));
    }
    for (size_t i = 0; i < shapes_b.size(); ++i) {
      sb.push_back(shapeFromDict(shapes_b[i].cast<py::dict>(), "shapes_b[" + std::to_string(i) + "]"));
      ob.push_back(poseArg(offsets_b[i].cast<Array>(), "offsets_b[" + std::to_string(i) + "]"));
    }
    if (sa.size() != offsets_a.size() || sb.size() != offsets_b.size()) {
      throw std::invalid_argument("groups_collide: one offset per shape");
    }
    requireShape(poses, {-1, 4, 4}, "poses");
    std::vector<Eigen::Isometry3d> relative(poses.shape(0));
    for (py::ssize_t i = 0; i < poses.shape(0); ++i) {
      relative[i] = rigidFromRowMajor(poses.data() + 16 * i, "poses[" + std::to_string(i) + "]");
    }
    py::array_t<bool> out({poses.shape(0)});
    bool* o = out.mutable_data();
    {
      py::gil_scoped_release release;
      const std::vector<bool> hits = groupsCollide(sa, oa, sb, ob, relative);
      for (size_t i = 0; i < hits.size(); ++i) o[i] = hits[i];
    }
    return out;
  }, py::arg("shapes_a"), py::arg("offsets_a"), py::arg("shapes_b"), py::arg("offsets_b"),
     py::arg("poses"));

  py::class_<CollisionScene>(m, "CollisionScene")
      .def(py::init<const RobotModel&>(), py::arg("model"))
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
        for (size_t i = 0; i < shapes.size(); ++i) {
          ss.push_back(shapeFromDict(shapes[i].cast<py::dict>(), "object " + name));
        }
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
        self.detachObject(name, armsVector(self, arm_q, "q"));
      })
      .def("remove_object", &CollisionScene::removeObject)
      .def("object_names", &CollisionScene::objectNames)
      .def("link_names_with_geometry", &CollisionScene::linkNamesWithGeometry)
      .def("set_cable_options", &CollisionScene::setCableOptions, py::arg("radius"),
           py::arg("tail_trim"), py::arg("ignore"))
      .def_property_readonly("check_count", &CollisionScene::checkCount)
      .def_property_readonly("narrow_phase_count", &CollisionScene::narrowPhaseCount)
      .def("is_valid", [](CollisionScene& self, const Array& q, const py::object& cable) {
        Array storage;
        const double* qp = armsVector(self, q, "q");
        const CablePolyline c = cableArg(cable, storage);
        py::gil_scoped_release release;
        return self.isValid(qp, c);
      }, py::arg("q"), py::arg("cable") = py::none())
      .def("collisions", [](CollisionScene& self, const Array& q, const py::object& cable) {
        Array storage;
        const double* qp = armsVector(self, q, "q");
        const CablePolyline c = cableArg(cable, storage);
        std::vector<NamePair> pairs;
        {
          py::gil_scoped_release release;
          pairs = self.collisions(qp, c);
        }
        return pairList(pairs);
      }, py::arg("q"), py::arg("cable") = py::none())
      .def("distance", [](CollisionScene& self, const Array& q, const py::object& cable) {
        Array storage;
        const double* qp = armsVector(self, q, "q");
        const CablePolyline c = cableArg(cable, storage);
        DistanceAnswer d;
        {
          py::gil_scoped_release release;
          d = self.distance(qp, c);
        }
        py::dict out;
        out["distance"] = d.distance;
        out["in_collision"] = d.in_collision;
        out["pair"] = py::make_tuple(d.pair.first, d.pair.second);
        out["points"] = py::make_tuple(Eigen::Vector3d(d.point_a), Eigen::Vector3d(d.point_b));
        return out;
      }, py::arg("q"), py::arg("cable") = py::none())
      .def("check_path", [](CollisionScene& self, const Array& qs, const py::object& cables) {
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
        for (py::ssize_t i = 0; i < count * n; ++i) {
          if (!std::isfinite(qs.data()[i])) {
            throw std::invalid_argument("qs row " + std::to_string(i / n) + " contains NaN or inf");
          }
        }
        py::array_t<bool> ok({count});
        std::vector<std::vector<NamePair>> pairs(count);
        bool* okp = ok.mutable_data();
        {
          py::gil_scoped_release release;
          for (py::ssize_t i = 0; i < count; ++i) {
            CablePolyline c;
            if (k) {
              c.points = cable_storage.data() + static_cast<py::ssize_t>(3) * k * i;
              c.count = k;
            }
            // One full pass gives both answers: a state is valid when no pair collides.
            pairs[i] = self.collisions(qs.data() + n * i, c);
            okp[i] = pairs[i].empty();
          }
        }
        py::list named;
        for (const auto& p : pairs) named.append(pairList(p));
        return py::make_tuple(ok, named);
      }, py::arg("qs"), py::arg("cables") = py::none())
      .def("robot_contact_counts", [](CollisionScene& self, const Array& qs) {
        const int n = self.totalArmDof();
        requireShape(qs, {-1, n}, "qs");
        std::map<NamePair, int> counts;
        {
          py::gil_scoped_release release;
          for (py::ssize_t i = 0; i < qs.shape(0); ++i) {
            for (const NamePair& p : self.allRobotContacts(qs.data() + n * i)) ++counts[p];
          }
        }
        py::dict out;
        for (const auto& [p, c] : counts) out[py::make_tuple(p.first, p.second)] = c;
        return out;
      })
      .def("plan_arm", [](CollisionScene& self, const std::string& arm, const Array& start,
                          const Array& goal, const Array& all_arms, const py::object& other_path,
                          double resolution, double time_limit, uint64_t seed, int shortcut_rounds,
                          const py::object& tool_cable) {
        PlanRequest request;
        if (!tool_cable.is_none()) {
          // (tail in TCP (3,), normal in TCP (3,), length, anchor (3,))
          const py::tuple c = tool_cable.cast<py::tuple>();
          if (c.size() != 4) throw py::value_error("tool_cable: expected (tail, normal, length, anchor)");
          const Array tail = c[0].cast<Array>(), normal = c[1].cast<Array>(), anchor = c[3].cast<Array>();
          request.cable_tail_in_tcp = Eigen::Vector3d(jointVector(tail, 3, "tool_cable tail"));
          request.cable_normal_in_tcp = Eigen::Vector3d(jointVector(normal, 3, "tool_cable normal"));
          request.cable_length = c[2].cast<double>();
          request.cable_anchor = Eigen::Vector3d(jointVector(anchor, 3, "tool_cable anchor"));
          if (!(request.cable_length > 0.0) || !std::isfinite(request.cable_length)) {
            throw py::value_error("tool_cable: the length must be positive");
          }
        }
        request.arm = arm;
        const int dof = self.model().arm(arm).dof();
        const double* s = jointVector(start, dof, "q_start");
        const double* g = jointVector(goal, dof, "q_goal");
        const double* o = armsVector(self, all_arms, "q_other");
        request.start.assign(s, s + dof);
        request.goal.assign(g, g + dof);
        request.all_arms.assign(o, o + self.totalArmDof());
        if (!other_path.is_none()) {
          const Array path = other_path.cast<Array>();
          requireShape(path, {-1, self.totalArmDof()}, "other_path");
          for (py::ssize_t i = 0; i < path.shape(0); ++i) {
            request.other_path.emplace_back(path.data() + i * self.totalArmDof(),
                                            path.data() + (i + 1) * self.totalArmDof());
          }
        }
        request.resolution = resolution;
        request.time_limit = time_limit;
        request.seed = seed;
        request.shortcut_rounds = shortcut_rounds;
        PlanResult r;
        {
          py::gil_scoped_release release;
          r = planArm(self, request);
        }
        py::dict out;
        out["success"] = r.success;
        out["reason"] = r.reason;
        Array path({static_cast<py::ssize_t>(r.path.size()), static_cast<py::ssize_t>(dof)});
        for (size_t i = 0; i < r.path.size(); ++i) {
          std::copy(r.path[i].begin(), r.path[i].end(), path.mutable_data() + i * dof);
        }
        out["path"] = path;
        out["waypoints"] = r.waypoints;
        out["direct"] = r.direct;
        out["validity_checks"] = r.validity_checks;
        out["seconds"] = r.seconds;
        return out;
      }, py::arg("arm"), py::arg("q_start"), py::arg("q_goal"), py::arg("q_all"),
         py::arg("other_path") = py::none(), py::arg("resolution") = 0.02,
         py::arg("time_limit") = 1.0, py::arg("seed") = 0, py::arg("shortcut_rounds") = 100,
         py::arg("tool_cable") = py::none());

  // --- angle accumulation ---
  {
    // NaN and range checks live in the core, which names the argument too.
    const auto vec3 = [](const Array& a, const char* what) {
      requireShape(a, {3}, what);
      return Eigen::Vector3d(a.data());
    };
    m.def("angle_accumulation", [vec3](const Array& tool_poses, const Array& anchors, const Array& tail,
                                       const Array& tail_normal, const Array& side_axis, double beta,
                                       int max_depth) {
      requireShape(tool_poses, {-1, 4, 4}, "tool_poses");
      const py::ssize_t n = tool_poses.shape(0);
      requireShape(anchors, {n, 3}, "anchors");
      TailGeometry geometry;
      geometry.tail = vec3(tail, "tail");
      geometry.tail_normal = vec3(tail_normal, "tail_normal");
      geometry.side_axis = vec3(side_axis, "side_axis");
      geometry.beta = beta;
      AccOptions options;
      options.max_depth = max_depth;
      Array bending(n), phi(n), unwrapped(n), acc(n), acc_ee(n), acc_tool(n);
      const AccOutputs out{bending.mutable_data(), phi.mutable_data(), unwrapped.mutable_data(),
                           acc.mutable_data(), acc_ee.mutable_data(), acc_tool.mutable_data()};
      AccSummary summary;
      {
        py::gil_scoped_release release;
        summary = angleAccumulation(tool_poses.data(), anchors.data(), static_cast<std::size_t>(n), geometry,
                                    out, options);
      }
      py::dict d;
      d["bending"] = bending;
      d["phi"] = phi;
      d["phi_unwrapped"] = unwrapped;
      d["acc"] = acc;
      d["acc_ee"] = acc_ee;
      d["acc_tool"] = acc_tool;
      d["subdivisions"] = summary.subdivided_intervals;
      d["midpoints"] = summary.midpoints;
      d["unresolved_steps"] = py::array_t<int>(static_cast<py::ssize_t>(summary.unresolved.size()),
                                               summary.unresolved.data());
      return d;
    }, py::arg("tool_poses"), py::arg("anchors"), py::arg("tail"), py::arg("tail_normal"),
       py::arg("side_axis"), py::arg("beta"), py::arg("max_depth") = 12,
       "A_cc of SPEC 4 over a state sequence: (N,4,4) tool poses, (N,3) anchors.");
    m.def("side_axis", [vec3](const Array& hand_point, const Array& tail, const Array& tail_normal,
                              double min_offset) {
      return sideAxis(vec3(hand_point, "hand_point"), vec3(tail, "tail"), vec3(tail_normal, "tail_normal"),
                      min_offset);
    }, py::arg("hand_point"), py::arg("tail"), py::arg("tail_normal"), py::arg("min_offset") = 1e-9);
    m.def("grasp_angle", [vec3](const Array& points, const Array& tail, const Array& tail_normal) {
      requireShape(points, {-1, 3}, "points");
      return graspAngle(points.data(), static_cast<std::size_t>(points.shape(0)), vec3(tail, "tail"),
                        vec3(tail_normal, "tail_normal"));
    }, py::arg("points"), py::arg("tail"), py::arg("tail_normal"));
    m.attr("MIN_GRASP_ANGLE") = kMinGraspAngle;
  }

  // --- CMMS slider candidates ---
  m.def("slider_candidates", [](CollisionScene& scene, const std::string& slider_arm,
                                const std::string& slider_object, const std::vector<std::string>& touch_links,
                                const Array& tool_poses, const Array& all_arms, const Array& tail,
                                const Array& tail_normal, const Array& anchor, const Array& placements,
                                const Array& lifts, double z_min, const Array& tcp_in_slider,
                                const Array& slider_in_tcp, const Array& seed, const CableShapeOptions& cable,
                                int max_attempts) {
    SliderCandidateRequest request;
    request.slider_in_tcp = poseArg(slider_in_tcp, "slider_in_tcp");
    request.slider_arm = slider_arm;
    request.slider_object = slider_object;
    request.touch_links = touch_links;
    requireShape(tool_poses, {-1, 4, 4}, "tool_poses");
    const py::ssize_t n = tool_poses.shape(0);
    const int total = scene.totalArmDof();
    requireShape(all_arms, {n, total}, "all_arms");
    for (py::ssize_t i = 0; i < n; ++i) {
      request.tool_poses.push_back(rigidFromRowMajor(tool_poses.data() + 16 * i, "tool_poses[" + std::to_string(i) + "]"));
      request.all_arms.emplace_back(all_arms.data() + i * total, all_arms.data() + (i + 1) * total);
    }
    for (const auto& [arr, dst, what] : {std::make_tuple(&tail, &request.tail, "tail"),
                                         std::make_tuple(&tail_normal, &request.tail_normal, "tail_normal"),
                                         std::make_tuple(&anchor, &request.anchor, "anchor")}) {
      *dst = Eigen::Vector3d(jointVector(*arr, 3, what));
    }
    requireShape(tcp_in_slider, {-1, 4, 4}, "tcp_in_slider");
    for (py::ssize_t g = 0; g < tcp_in_slider.shape(0); ++g) {
      request.tcp_in_slider.push_back(rigidFromRowMajor(tcp_in_slider.data() + 16 * g, "tcp_in_slider[" + std::to_string(g) + "]"));
    }
    const int dof = scene.model().arm(slider_arm).dof();
    const double* s = jointVector(seed, dof, "seed");
    request.seed.assign(s, s + dof);
    requireShape(placements, {-1, 3}, "placements");
    requireShape(lifts, {placements.shape(0)}, "lifts");
    for (py::ssize_t k = 0; k < placements.shape(0); ++k) {
      request.placements.push_back({Eigen::Vector3d(placements.data() + 3 * k), lifts.data()[k]});
    }
    request.z_min = z_min;
    request.cable = cable;
    request.ik.max_attempts = max_attempts;
    SliderCandidates c;
    {
      py::gil_scoped_release release;
      c = sliderCandidates(scene, request);
    }
    Array positions({n, py::ssize_t(3)}), poses({n, py::ssize_t(4), py::ssize_t(4)}), q({n, py::ssize_t(dof)});
    py::array_t<int> grasp({n}), verdict({n}), placement({n});
    const py::ssize_t points = cablePointCount(cable);
    Array cables({n, points, py::ssize_t(3)});
    for (py::ssize_t i = 0; i < n; ++i) {
      placement.mutable_data()[i] = c.placement[i];
      writePoints(c.cables[i], cables.mutable_data() + i * points * 3);
      for (int k = 0; k < 3; ++k) positions.mutable_data()[3 * i + k] = c.positions[i][k];
      writeRowMajor(c.slider_poses[i], poses.mutable_data() + 16 * i);
      grasp.mutable_data()[i] = c.grasp[i];
      verdict.mutable_data()[i] = static_cast<int>(c.verdict[i]);
      for (int j = 0; j < dof; ++j) q.mutable_data()[i * dof + j] = c.q[i].empty() ? NAN : c.q[i][j];
    }
    py::dict out;
    out["positions"] = positions;
    out["slider_poses"] = poses;
    out["grasp"] = grasp;
    out["q"] = q;
    out["verdict"] = verdict;
    out["placement"] = placement;
    out["cables"] = cables;
    out["ik_calls"] = c.ik_calls;
    out["collision_checks"] = c.collision_checks;
    return out;
  }, py::arg("scene"), py::arg("slider_arm"), py::arg("slider_object"), py::arg("touch_links"),
     py::arg("tool_poses"), py::arg("all_arms"), py::arg("tail"), py::arg("tail_normal"), py::arg("anchor"),
     py::arg("placements"), py::arg("lifts"), py::arg("z_min"), py::arg("tcp_in_slider"), py::arg("slider_in_tcp"),
     py::arg("seed"), py::arg("cable"), py::arg("max_attempts") = 20);

  // --- Timed bridge over a CMMS gap ---
  m.def("timed_bridge", [](CollisionScene& scene, const std::string& arm, const Array& start, const Array& goal,
                           const Array& others, const Array& tool_poses, const Array& tail, const Array& tail_normal,
                           const Array& anchor, const Array& slider_in_tcp, const CableShapeOptions& cable,
                           double max_bend, double resolution, double time_limit, std::uint64_t seed) {
    TimedBridgeRequest r;
    r.arm = arm;
    const int dof = scene.model().arm(arm).dof();
    const double* a = jointVector(start, dof, "start");
    const double* b = jointVector(goal, dof, "goal");
    r.start.assign(a, a + dof);
    r.goal.assign(b, b + dof);
    const int total = scene.totalArmDof();
    requireShape(others, {-1, total}, "others");
    const py::ssize_t n = others.shape(0);
    requireShape(tool_poses, {n, 4, 4}, "tool_poses");
    for (py::ssize_t i = 0; i < n; ++i) {
      r.others.emplace_back(others.data() + i * total, others.data() + (i + 1) * total);
      r.tool_poses.push_back(rigidFromRowMajor(tool_poses.data() + 16 * i, "tool_poses[" + std::to_string(i) + "]"));
    }
    r.tail = Eigen::Vector3d(jointVector(tail, 3, "tail"));
    r.tail_normal = Eigen::Vector3d(jointVector(tail_normal, 3, "tail_normal"));
    r.anchor = Eigen::Vector3d(jointVector(anchor, 3, "anchor"));
    r.slider_in_tcp = poseArg(slider_in_tcp, "slider_in_tcp");
    r.cable = cable;
    r.max_bend = max_bend;
    r.resolution = resolution;
    r.time_limit = time_limit;
    r.seed = seed;
    TimedBridgeResult result;
    {
      py::gil_scoped_release release;
      result = planTimedBridge(scene, r);
    }
    const py::ssize_t m = static_cast<py::ssize_t>(result.q.size());
    Array q({m, py::ssize_t(dof)});
    py::array_t<int> index({m});
    for (py::ssize_t k = 0; k < m; ++k) {
      index.mutable_data()[k] = result.index[k];
      for (int j = 0; j < dof; ++j) q.mutable_data()[k * dof + j] = result.q[k][j];
    }
    py::dict out;
    out["success"] = result.success;
    out["reason"] = result.reason;
    out["index"] = index;
    out["q"] = q;
    out["validity_checks"] = result.validity_checks;
    out["nodes"] = result.nodes;
    return out;
  }, py::arg("scene"), py::arg("arm"), py::arg("start"), py::arg("goal"), py::arg("others"), py::arg("tool_poses"),
     py::arg("tail"), py::arg("tail_normal"), py::arg("anchor"), py::arg("slider_in_tcp"), py::arg("cable"),
     py::arg("max_bend"), py::arg("resolution"), py::arg("time_limit"), py::arg("seed"));

  // --- Cable shape ---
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
      .def_readonly("slack_points", &CableShapeOptions::slack_points);
  m.def("catenary", [](const Array& from, const Array& to, double length, int points, double floor_z) {
    const std::vector<Eigen::Vector3d> curve = catenary(Eigen::Vector3d(jointVector(from, 3, "from")),
                                                        Eigen::Vector3d(jointVector(to, 3, "to")), length, points,
                                                        floor_z);
    Array out({py::ssize_t(curve.size()), py::ssize_t(3)});
    writePoints(curve, out.mutable_data());
    return out;
  }, py::arg("start"), py::arg("end"), py::arg("length"), py::arg("points"), py::arg("floor_z") = -1e9);
  m.def("cables_through_slider", [](const Array& tails, const Array& sliders, const Array& anchor,
                                    const CableShapeOptions& options) {
    requireShape(tails, {-1, 3}, "tails");
    const py::ssize_t n = tails.shape(0);
    requireShape(sliders, {n, 3}, "sliders");
    const Eigen::Vector3d f(jointVector(anchor, 3, "anchor"));
    const py::ssize_t points = cablePointCount(options);
    Array out({n, points, py::ssize_t(3)});
    for (py::ssize_t i = 0; i < n; ++i) {
      writePoints(cableThroughSlider(Eigen::Vector3d(tails.data() + 3 * i), Eigen::Vector3d(sliders.data() + 3 * i),
                                     f, options),
                  out.mutable_data() + i * points * 3);
    }
    return out;
  }, py::arg("tails"), py::arg("sliders"), py::arg("anchor"), py::arg("options"));
  m.def("cables_reach", [](const Array& tails, const Array& sliders, const Array& anchor,
                           const CableShapeOptions& options) {
    requireShape(tails, {-1, 3}, "tails");
    const py::ssize_t n = tails.shape(0);
    requireShape(sliders, {n, 3}, "sliders");
    const Eigen::Vector3d f(jointVector(anchor, 3, "anchor"));
    py::array_t<bool> out(n);
    for (py::ssize_t i = 0; i < n; ++i)
      out.mutable_data()[i] = cableReaches(Eigen::Vector3d(tails.data() + 3 * i),
                                           Eigen::Vector3d(sliders.data() + 3 * i), f, options);
    return out;
  }, py::arg("tails"), py::arg("sliders"), py::arg("anchor"), py::arg("options"),
     "Per state, whether the cable runs T -> S -> anchor at all (always with a balancer).");
}
