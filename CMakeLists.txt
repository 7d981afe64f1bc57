cmake_minimum_required(VERSION 3.22)
project(tetherplan LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

option(TETHERPLAN_BUILD_TESTS "Build the C++ unit tests (GoogleTest)" OFF)
option(TETHERPLAN_BUILD_PYTHON "Build the pybind11 module tetherplan._core" ON)

find_package(Eigen3 REQUIRED NO_MODULE)
find_package(orocos_kdl REQUIRED)
find_package(urdfdom REQUIRED)
find_package(fcl REQUIRED)
find_package(ompl REQUIRED)
find_package(nanoflann REQUIRED)
find_package(Threads REQUIRED)

# One folder per layer; a folder includes only the folders listed before it.
add_library(tetherplan_core STATIC
  cpp/src/util/rng.cpp
  cpp/src/util/checks.cpp
  cpp/src/util/status.cpp
  cpp/src/model/robot_model.cpp
  cpp/src/model/kinematics.cpp
  cpp/src/model/ik_solver.cpp
  cpp/src/collision/closed_form.cpp
  cpp/src/collision/volumes.cpp
  cpp/src/collision/joint_pair_map.cpp
  cpp/src/collision/narrow_phase.cpp
  cpp/src/collision/shape.cpp
  cpp/src/collision/scene.cpp
  cpp/src/collision/scene_clearance.cpp
  cpp/src/collision/scene_pair_maps.cpp
  cpp/src/collision/scene_pairs.cpp
  cpp/src/collision/scene_queries.cpp
  cpp/src/collision/scene_workers.cpp
  cpp/src/collision/static_tree.cpp
  cpp/src/cable/angle_accumulation.cpp
  cpp/src/cable/cable_shape.cpp
  cpp/src/cable/cmms_candidates.cpp
  cpp/src/cable/laid_cable.cpp
  cpp/src/cable/rope_cable.cpp
  cpp/src/cable/polyline.cpp
  cpp/src/planning/plan_arm.cpp
  cpp/src/planning/timed_bridge.cpp
  cpp/src/planning/dual_bridge.cpp
  cpp/src/planning/held_cable.cpp
)
target_include_directories(tetherplan_core PUBLIC
  ${CMAKE_CURRENT_SOURCE_DIR}/cpp/include
  ${orocos_kdl_INCLUDE_DIRS}
  ${urdfdom_INCLUDE_DIRS}
  ${OMPL_INCLUDE_DIRS})
target_link_libraries(tetherplan_core PUBLIC Eigen3::Eigen ${orocos_kdl_LIBRARIES} ${urdfdom_LIBRARIES}
  fcl ${OMPL_LIBRARIES} Threads::Threads)
# Header-only; the planner's nearest-neighbour structure.
target_link_libraries(tetherplan_core PRIVATE nanoflann::nanoflann)
# Calls inside the core go straight to their targets (no PLT, inlining
# allowed): it is linked into one module, where nothing interposes them.
target_compile_options(tetherplan_core PRIVATE -Wall -Wextra -fno-semantic-interposition)
# Hidden symbols: the module's calls into the core bind at link time, not
# through the PLT on every call of the per-state hot loop.
set_target_properties(tetherplan_core PROPERTIES CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)

if(TETHERPLAN_BUILD_PYTHON)
  find_package(Python COMPONENTS Interpreter Development.Module REQUIRED)
  find_package(pybind11 CONFIG REQUIRED)
  pybind11_add_module(_core
    cpp/bindings/module.cpp
    cpp/bindings/convert.cpp
    cpp/bindings/bind_util.cpp
    cpp/bindings/bind_model.cpp
    cpp/bindings/bind_collision.cpp
    cpp/bindings/bind_cable.cpp
    cpp/bindings/bind_planning.cpp)
  target_link_libraries(_core PRIVATE tetherplan_core)
  install(TARGETS _core DESTINATION tetherplan)
endif()

if(TETHERPLAN_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_executable(tetherplan_tests
    cpp/tests/model/test_robot_model.cpp
    cpp/tests/model/test_ik.cpp
    cpp/tests/collision/test_scene.cpp
    cpp/tests/collision/test_volumes.cpp
    cpp/tests/collision/test_joint_pair_map.cpp
    cpp/tests/planning/test_plan_arm.cpp
    cpp/tests/planning/test_nearest_neighbors.cpp
    cpp/tests/planning/test_held_cable.cpp
    cpp/tests/cable/test_angle_accumulation.cpp
    cpp/tests/cable/test_cable_shape.cpp
    cpp/tests/cable/test_cmms_candidates.cpp
    cpp/tests/cable/test_laid_cable.cpp
    cpp/tests/cable/test_rope_cable.cpp
    cpp/tests/util/test_checks.cpp
    cpp/tests/util/test_status.cpp)
  target_link_libraries(tetherplan_tests PRIVATE tetherplan_core GTest::gtest GTest::gtest_main)
  # The volume tests also reach the collision folder's private narrow phase,
  # the nearest-neighbour tests the planning folder's private structure.
  target_include_directories(tetherplan_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/cpp/tests
    ${CMAKE_CURRENT_SOURCE_DIR}/cpp/src/collision ${CMAKE_CURRENT_SOURCE_DIR}/cpp/src/planning)
  target_link_libraries(tetherplan_tests PRIVATE nanoflann::nanoflann)
  target_compile_definitions(tetherplan_tests PRIVATE
    TETHERPLAN_MODELS_DIR="${CMAKE_CURRENT_SOURCE_DIR}/python/tetherplan/models")
  include(GoogleTest)
  gtest_discover_tests(tetherplan_tests)
endif()
