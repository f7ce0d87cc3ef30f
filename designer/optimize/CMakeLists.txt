find_library(NLOPT_LIBRARY NAMES nlopt REQUIRED)
find_path(NLOPT_INCLUDE_DIR nlopt.hpp REQUIRED)
designer_module(optimize
  SOURCES Minimize.cpp
  PUBLIC_DEPS designer::core
  PRIVATE_DEPS ${NLOPT_LIBRARY} nlohmann_json::nlohmann_json)
target_include_directories(designer_optimize SYSTEM PRIVATE ${NLOPT_INCLUDE_DIR})
