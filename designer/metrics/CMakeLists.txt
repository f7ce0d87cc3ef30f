designer_module(metrics
  SOURCES SteadyState.cpp
  PUBLIC_DEPS designer::core)
