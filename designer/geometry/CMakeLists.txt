designer_module(geometry
  SOURCES ClosedForm.cpp GmshModel.cpp FeedZoneCad.cpp FeedZoneExport.cpp TestVessels.cpp
  PUBLIC_DEPS designer::core designer::params designer::mesh
  PRIVATE_DEPS gmsh::gmsh nlohmann_json::nlohmann_json)
