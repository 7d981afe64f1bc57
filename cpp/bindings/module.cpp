// tetherplan._core: the compiled core's Python module. Numpy in and out,
// results as classes with read-only attributes, outcomes as enums, the GIL
// released in every long call; C++ argument errors become ValueError.
#include "bindings.hpp"
#include "tetherplan/model/robot_model.hpp"

PYBIND11_MODULE(_core, m) {
  namespace py = pybind11;
  using namespace tetherplan::bindings;
  m.doc() = "tetherplan's compiled core: kinematics, IK, collision, planning, cable geometry and A_cc.";
  py::register_exception<tetherplan::ModelError>(m, "ModelError", PyExc_ValueError);
  bindUtil(m);
  bindModel(m);
  bindCollision(m);
  bindCable(m);
  bindPlanning(m);
}
