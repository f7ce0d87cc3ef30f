designer_module(estimate
  SOURCES Estimate.cpp
  PUBLIC_DEPS designer::core designer::params designer::materials)
