designer_module(dem
  SOURCES Engine.cpp
  PUBLIC_DEPS designer::core)
