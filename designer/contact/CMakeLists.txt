designer_module(contact
  SOURCES TwoStageHysteresis.cpp
  PUBLIC_DEPS designer::core)
