designer_module(jobs
  SOURCES LocalBackend.cpp SlurmBackend.cpp
  PUBLIC_DEPS designer::core)
