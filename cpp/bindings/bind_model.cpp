// model/: the robot model (URDF -> tree), arm chains (FK, Jacobian,
// manipulability) and IK.
#include <chrono>
#include <cmath>
#include <string>
#include <vector>

#include <pybind11/eigen.h>
#include <pybind11/stl.h>

#include "bindings.hpp"
#include "tetherplan/model/ik_solver.hpp"
#include "tetherplan/model/robot_model.hpp"
#include "tetherplan/util/rng.hpp"

namespace tetherplan::bindings {

namespace {

// The result of ik_batch: one row per pose.
struct IkBatch {
  Array q;           // (N, dof), NaN rows where no solution was found
  BoolArray success;  // (N,)
  IntArray attempts;  // (N,)
  Array seconds;      // (N,) wall time of each solve, failures included
};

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

using Solver = IkResult (*)(const ArmChain&, const Eigen::Isometry3d&, const double*, uint64_t,
                            const IkOptions&);

// (q or None, IkInfo): the solution and how it was found.
py::tuple ikOne(const RobotModel& model, const std::string& arm_name, const Array& pose,
                const py::object& seed, uint64_t rng_seed, const IkOptions& options, Solver solver) {
  const ArmChain& arm = model.arm(arm_name);
  const Eigen::Isometry3d target = poseArg(pose, "pose");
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
  py::object q = result.success ? py::object(vectorArray(result.q.data(), result.q.size())) : py::none();
  return py::make_tuple(q, result);
}

// Solves every pose of a (N,4,4) stack; item i's random stream is seeded from
// (rng_seed, i), so a single ik() call matches row 0 of a batch. The time of
// each solve is measured here so that benchmarks see no Python overhead.
IkBatch ikMany(const RobotModel& model, const std::string& arm_name, const Array& poses,
               const py::object& seeds, uint64_t rng_seed, const IkOptions& options, Solver solver) {
  const ArmChain& arm = model.arm(arm_name);
  const std::vector<Eigen::Isometry3d> targets = poseStack(poses, "poses");
  const py::ssize_t count = static_cast<py::ssize_t>(targets.size());
  const int n = arm.dof();
  Array seed_array;
  const double* seed_ptr = nullptr;
  bool one_seed = false;
  if (!seeds.is_none()) {
    seed_array = seeds.cast<Array>();
    one_seed = seed_array.ndim() == 1;
    seed_ptr = one_seed ? jointVector(seed_array, n, "seeds") : jointRows(seed_array, n, "seeds", count);
  }
  IkBatch out{Array({count, static_cast<py::ssize_t>(n)}), BoolArray(count), IntArray(count), Array(count)};
  double* q_ptr = out.q.mutable_data();
  double* seconds_ptr = out.seconds.mutable_data();
  bool* ok_ptr = out.success.mutable_data();
  int* attempts_ptr = out.attempts.mutable_data();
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
  return out;
}

Array fkBatch(const RobotModel& self, const std::string& arm_name, const Array& qs) {
  const ArmChain& arm = self.arm(arm_name);
  const int n = arm.dof();
  const double* in = jointRows(qs, n, "qs");
  const py::ssize_t count = qs.shape(0);
  Array out({count, py::ssize_t(4), py::ssize_t(4)});
  double* o = out.mutable_data();
  {
    py::gil_scoped_release release;
    for (py::ssize_t i = 0; i < count; ++i) writeRowMajor(arm.fk(in + i * n), o + 16 * i);
  }
  return out;
}

Array manipulabilityBatch(const RobotModel& self, const std::string& arm_name, const Array& qs, bool penalized) {
  const ArmChain& arm = self.arm(arm_name);
  const int dof = arm.dof();
  const double* q = jointRows(qs, dof, "qs");
  const py::ssize_t n = qs.shape(0);
  Array out(n);
  double* m = out.mutable_data();
  {
    py::gil_scoped_release release;
    for (py::ssize_t i = 0; i < n; ++i) {
      m[i] = penalized ? arm.penalizedManipulability(q + i * dof) : arm.manipulability(q + i * dof);
    }
  }
  return out;
}

Array linkPoses(const RobotModel& self, const Array& q_full) {
  const int n = static_cast<int>(self.movableJointNames().size());
  const double* qp = jointVector(q_full, n, "q_full");
  std::vector<Eigen::Isometry3d> poses;
  self.linkPoses(Eigen::Map<const Eigen::VectorXd>(qp, n), poses);
  return poseStackArray(poses);
}

std::vector<std::string> jointNames(const RobotModel& self) {
  std::vector<std::string> names;
  for (const JointInfo& j : self.joints()) names.push_back(j.name);
  return names;
}

const char* kindName(CollisionElement::Kind kind) {
  switch (kind) {
    case CollisionElement::Kind::Box: return "box";
    case CollisionElement::Kind::Cylinder: return "cylinder";
    case CollisionElement::Kind::Sphere: return "sphere";
    case CollisionElement::Kind::Mesh: return "mesh";
  }
  return "unknown";
}

void bindResults(py::module_& m) {
  py::class_<IkResult>(m, "IkInfo", "How one IK solve went.")
      .def_readonly("success", &IkResult::success)
      .def_readonly("attempts", &IkResult::attempts)
      .def_readonly("iterations", &IkResult::iterations)
      .def_readonly("position_error", &IkResult::position_error)
      .def_readonly("rotation_error", &IkResult::rotation_error)
      .def("__repr__", [](const IkResult& r) {
        return Repr("IkInfo").flag("success", r.success).integer("attempts", r.attempts)
            .integer("iterations", r.iterations).number("position_error", r.position_error)
            .number("rotation_error", r.rotation_error).str();
      });
  py::class_<IkBatch>(m, "IkBatch", "IK for a stack of poses, one row each.")
      .def_readonly("q", &IkBatch::q)
      .def_readonly("success", &IkBatch::success)
      .def_readonly("attempts", &IkBatch::attempts)
      .def_readonly("seconds", &IkBatch::seconds)
      .def("__repr__", [](const IkBatch& b) {
        return Repr("IkBatch").array("q", b.q).integer("solved", py::int_(py::array(b.success).attr("sum")()))
            .str();
      });
  py::class_<JointInfo>(m, "JointInfo", "One URDF joint.")
      .def_readonly("name", &JointInfo::name)
      .def_readonly("parent_link", &JointInfo::parent_link)
      .def_readonly("child_link", &JointInfo::child_link)
      .def_readonly("movable", &JointInfo::movable)
      .def_readonly("continuous", &JointInfo::continuous)
      .def_readonly("prismatic", &JointInfo::prismatic)
      .def_readonly("lower", &JointInfo::lower)
      .def_readonly("upper", &JointInfo::upper)
      .def("__repr__", [](const JointInfo& j) {
        return Repr("JointInfo").text("name", j.name).text("parent_link", j.parent_link)
            .text("child_link", j.child_link).flag("movable", j.movable).number("lower", j.lower)
            .number("upper", j.upper).str();
      });
  py::class_<CollisionElement>(m, "CollisionElement", "One <collision> element of a URDF link.")
      .def_readonly("link", &CollisionElement::link)
      .def_property_readonly("kind", [](const CollisionElement& e) { return kindName(e.kind); },
                             "box, cylinder, sphere or mesh")
      .def_property_readonly("dims", [](const CollisionElement& e) { return pointArray(e.dims); },
                             "box: sizes; cylinder: (radius, length, 0); sphere: (radius, 0, 0)")
      .def_property_readonly("origin", [](const CollisionElement& e) { return poseArray(e.origin); },
                             "(4, 4) in the link frame")
      .def_readonly("mesh_filename", &CollisionElement::mesh_filename)
      .def_property_readonly("mesh_scale", [](const CollisionElement& e) { return pointArray(e.mesh_scale); })
      .def("__repr__", [](const CollisionElement& e) {
        Repr r("CollisionElement");
        r.text("link", e.link).text("kind", kindName(e.kind));
        if (e.kind == CollisionElement::Kind::Mesh) r.text("mesh_filename", e.mesh_filename);
        return r.str();
      });
}

void bindKinematics(py::class_<RobotModel>& c) {
  c.def("fk", [](const RobotModel& self, const std::string& arm_name, const Array& q) {
     const ArmChain& arm = self.arm(arm_name);
     return poseArray(arm.fk(jointVector(q, arm.dof(), "q")));
   }, py::arg("arm"), py::arg("q"))
      .def("fk_batch", &fkBatch, py::arg("arm"), py::arg("qs"))
      .def("jacobian", [](const RobotModel& self, const std::string& arm_name, const Array& q) {
        const ArmChain& arm = self.arm(arm_name);
        Eigen::Isometry3d tip;
        ArmJacobian jac;
        arm.fkWithJacobian(jointVector(q, arm.dof(), "q"), tip, jac);
        return Eigen::MatrixXd(jac);
      }, py::arg("arm"), py::arg("q"))
      .def("manipulability", [](const RobotModel& self, const std::string& arm_name, const Array& q,
                                bool penalized) {
        const ArmChain& arm = self.arm(arm_name);
        const double* qp = jointVector(q, arm.dof(), "q");
        return penalized ? arm.penalizedManipulability(qp) : arm.manipulability(qp);
      }, py::arg("arm"), py::arg("q"), py::arg("penalized") = false)
      .def("manipulability_batch", &manipulabilityBatch, py::arg("arm"), py::arg("qs"),
           py::arg("penalized") = false)
      .def("link_poses", &linkPoses, py::arg("q_full"));
}

void bindIk(py::class_<RobotModel>& c) {
  c.def("ik", [](const RobotModel& self, const std::string& arm, const Array& pose, const py::object& seed,
                 uint64_t rng_seed, int max_attempts, int max_iterations, double pos_tol, double rot_tol,
                 double time_limit) {
     return ikOne(self, arm, pose, seed, rng_seed,
                  makeOptions(max_attempts, max_iterations, pos_tol, rot_tol, time_limit), &solveIk);
   }, py::arg("arm"), py::arg("pose"), py::arg("seed") = py::none(), py::arg("rng_seed") = 0,
   py::arg("max_attempts") = 100, py::arg("max_iterations") = 40, py::arg("position_tolerance") = 1e-5,
   py::arg("rotation_tolerance") = 1e-4, py::arg("time_limit") = 0.0,
   "(q or None, IkInfo)")
      .def("ik_batch", [](const RobotModel& self, const std::string& arm, const Array& poses,
                          const py::object& seeds, uint64_t rng_seed, int max_attempts, int max_iterations,
                          double pos_tol, double rot_tol, double time_limit) {
        return ikMany(self, arm, poses, seeds, rng_seed,
                      makeOptions(max_attempts, max_iterations, pos_tol, rot_tol, time_limit), &solveIk);
      }, py::arg("arm"), py::arg("poses"), py::arg("seeds") = py::none(), py::arg("rng_seed") = 0,
      py::arg("max_attempts") = 100, py::arg("max_iterations") = 40, py::arg("position_tolerance") = 1e-5,
      py::arg("rotation_tolerance") = 1e-4, py::arg("time_limit") = 0.0)
      .def("ik_batch_kdl_nr_jl", [](const RobotModel& self, const std::string& arm, const Array& poses,
                                    uint64_t rng_seed, int max_attempts, int max_iterations, double pos_tol,
                                    double rot_tol) {
        return ikMany(self, arm, poses, py::none(), rng_seed,
                      makeOptions(max_attempts, max_iterations, pos_tol, rot_tol, 0.0), &solveIkKdlNrJl);
      }, py::arg("arm"), py::arg("poses"), py::arg("rng_seed") = 0, py::arg("max_attempts") = 100,
      py::arg("max_iterations") = 40, py::arg("position_tolerance") = 1e-5, py::arg("rotation_tolerance") = 1e-4);
}

void bindStructure(py::class_<RobotModel>& c) {
  c.def_static("from_urdf_file", &RobotModel::fromUrdfFile, py::arg("path"))
      .def_static("from_urdf_string", &RobotModel::fromUrdfString, py::arg("xml"), py::arg("source"))
      .def_property_readonly("name", &RobotModel::name)
      .def_property_readonly("root_link", &RobotModel::rootLink)
      .def("link_names", &RobotModel::linkNames)
      .def("movable_joint_names", &RobotModel::movableJointNames)
      .def("has_link", &RobotModel::hasLink)
      .def("joint_names", &jointNames)
      .def("joint_info", &RobotModel::joint, py::arg("name"), py::return_value_policy::copy)
      .def("collision_elements", &RobotModel::collisionElements, py::return_value_policy::copy)
      .def("parent_link", &RobotModel::parentLink)
      .def("arm_tip_link", &RobotModel::armTipLink)
      .def("set_joint_position", &RobotModel::setJointPosition)
      .def("joint_positions", [](const RobotModel& self) { return Eigen::VectorXd(self.jointPositions()); })
      .def("__repr__", [](const RobotModel& self) {
        return Repr("RobotModel").text("name", self.name()).integer("links", self.linkNames().size())
            .integer("arms", self.armNames().size()).str();
      });
}

void bindArms(py::class_<RobotModel>& c) {
  c.def("add_arm", [](RobotModel& self, const std::string& arm, const std::string& base, const std::string& tip) {
     self.addArm(arm, base, tip);
   })
      .def("arm_names", &RobotModel::armNames)
      .def("arm_joint_names", [](const RobotModel& self, const std::string& arm) { return self.arm(arm).jointNames(); })
      .def("arm_urdf_limits", [](const RobotModel& self, const std::string& arm) {
        const ArmChain& a = self.arm(arm);
        return py::make_tuple(a.urdfLower(), a.urdfUpper());
      }, "(lower, upper)")
      .def("arm_limits", [](const RobotModel& self, const std::string& arm) {
        const ArmChain& a = self.arm(arm);
        return py::make_tuple(Eigen::VectorXd(a.lower()), Eigen::VectorXd(a.upper()));
      }, "(lower, upper): the planning limits")
      .def("set_planning_limits", [](RobotModel& self, const std::string& arm, const Eigen::VectorXd& lo,
                                     const Eigen::VectorXd& hi) { self.mutableArm(arm).setPlanningLimits(lo, hi); })
      .def("arm_base_pose", [](const RobotModel& self, const std::string& arm) {
        return poseArray(self.arm(arm).basePose());
      })
      .def("link_pose", [](const RobotModel& self, const std::string& link) { return poseArray(self.linkPose(link)); });
}

}  // namespace

void bindModel(py::module_& m) {
  bindResults(m);
  py::class_<RobotModel> model(m, "RobotModel");
  bindStructure(model);
  bindArms(model);
  bindKinematics(model);
  bindIk(model);
}

}  // namespace tetherplan::bindings
