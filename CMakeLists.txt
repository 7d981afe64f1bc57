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

add_library(tetherplan_core STATIC
  cpp/src/robot_model.cpp
  cpp/src/kinematics.cpp
  cpp/src/ik_solver.cpp
  cpp/src/rng.cpp
  cpp/src/collision.cpp
  cpp/src/motion.cpp
  cpp/src/cmms.cpp
  cpp/src/cable.cpp
  cpp/src/cable_shape.cpp
  cpp/src/timed_bridge.cpp
)
target_include_directories(tetherplan_core PUBLIC
  ${CMAKE_CURRENT_SOURCE_DIR}/cpp/include
  ${orocos_kdl_INCLUDE_DIRS}
  ${urdfdom_INCLUDE_DIRS}
  ${OMPL_INCLUDE_DIRS})
target_link_libraries(tetherplan_core PUBLIC Eigen3::Eigen ${orocos_kdl_LIBRARIES} ${urdfdom_LIBRARIES}
  fcl ${OMPL_LIBRARIES})
target_compile_options(tetherplan_core PRIVATE -Wall -Wextra)

if(TETHERPLAN_BUILD_PYTHON)
  find_package(Python COMPONENTS Interpreter Development.Module REQUIRED)
  find_package(pybind11 CONFIG REQUIRED)
  pybind11_add_module(_core cpp/bindings/tetherplan.cpp)
  target_link_libraries(_core PRIVATE tetherplan_core)
  install(TARGETS _core DESTINATION tetherplan)
endif()

if(TETHERPLAN_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_executable(tetherplan_tests
    cpp/tests/test_robot_model.cpp
    cpp/tests/test_ik.cpp
    cpp/tests/test_collision.cpp
    cpp/tests/test_motion.cpp
    cpp/tests/test_cmms.cpp
    cpp/tests/test_cable.cpp
    cpp/tests/test_cable_shape.cpp)
  target_link_libraries(tetherplan_tests PRIVATE tetherplan_core GTest::gtest GTest::gtest_main)
  target_include_directories(tetherplan_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/cpp/tests)
  target_compile_definitions(tetherplan_tests PRIVATE
    TETHERPLAN_MODELS_DIR="${CMAKE_CURRENT_SOURCE_DIR}/python/tetherplan/models")
  include(GoogleTest)
  gtest_discover_tests(tetherplan_tests)
endif()
