designer_module(mesh
  SOURCES TriangleMesh.cpp MeshChecks.cpp MeshFiles.cpp
  PUBLIC_DEPS designer::core
  PRIVATE_DEPS CGAL::CGAL assimp::assimp)
