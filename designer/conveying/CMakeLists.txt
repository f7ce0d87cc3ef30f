designer_module(conveying
  SOURCES Conveying.cpp Diagnostics.cpp
  PUBLIC_DEPS designer::core designer::params designer::materials designer::dem designer::metrics
  PRIVATE_DEPS designer::geometry designer::report nlohmann_json::nlohmann_json)
