designer_module(core
  SOURCES Error.cpp StagingDir.cpp Workers.cpp Text.cpp Interrupt.cpp Hash.cpp
  PUBLIC_DEPS fmt::fmt)
