designer_module(report
  SOURCES Svg.cpp HalfSectionDrawing.cpp
  PUBLIC_DEPS designer::core designer::params)
