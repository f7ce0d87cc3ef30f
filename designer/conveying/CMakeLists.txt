designer_module(conveying
  SOURCES Settings.cpp Request.cpp Section.cpp ConveyingCase.cpp Analysis.cpp Records.cpp Diagnostics.cpp Conveying.cpp
  PUBLIC_DEPS designer::core designer::params designer::materials designer::dem designer::metrics
  PRIVATE_DEPS designer::geometry designer::report nlohmann_json::nlohmann_json)
