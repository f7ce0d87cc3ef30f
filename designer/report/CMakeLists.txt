designer_module(report
  SOURCES Svg.cpp HalfSectionDrawing.cpp LinePlot.cpp MeshView.cpp
  PUBLIC_DEPS designer::core designer::params)
