designer_module(study
  SOURCES Sweep.cpp Results.cpp StudyLock.cpp SweepReport.cpp
  PUBLIC_DEPS designer::core designer::params designer::materials designer::conveying designer::jobs
  PRIVATE_DEPS designer::geometry designer::report nlohmann_json::nlohmann_json)
