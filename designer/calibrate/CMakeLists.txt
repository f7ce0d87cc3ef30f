designer_module(calibrate
  SOURCES Calibration.cpp
  PUBLIC_DEPS designer::core designer::params designer::materials designer::dem
  PRIVATE_DEPS designer::geometry designer::optimize nlohmann_json::nlohmann_json)
