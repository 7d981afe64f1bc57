// One registration function per folder of the core; module.cpp calls them
// in layer order (an enum or class is registered before any signature
// that names it).
#pragma once

#include "convert.hpp"

namespace tetherplan::bindings {

void bindUtil(py::module_& m);
void bindModel(py::module_& m);
void bindCollision(py::module_& m);
void bindCable(py::module_& m);
void bindPlanning(py::module_& m);

}  // namespace tetherplan::bindings
