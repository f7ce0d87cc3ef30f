designer_module(core
  SOURCES Error.cpp StagingDir.cpp Workers.cpp Text.cpp
  PUBLIC_DEPS fmt::fmt)
