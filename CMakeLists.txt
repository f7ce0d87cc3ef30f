cmake_minimum_required(VERSION 3.25)
project(designer VERSION 0.1.0 LANGUAGES CXX)

# designer: parametric feed zones for single-screw extruders that run regrind.
# Module libraries live under designer/; the link graph below is the architecture
# (see docs/architecture.md): a module may only link what it is allowed to use.

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(DESIGNER_BUILD_TESTS "Build the test suite" ON)
option(DESIGNER_WERROR "Treat warnings as errors" OFF)

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(DesignerWarnings)
include(DesignerDependencies)

add_subdirectory(designer)

if(DESIGNER_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
