designer_module(dem
  SOURCES Engine.cpp Case.cpp MaterialBlock.cpp Runner.cpp Table.cpp
  PUBLIC_DEPS designer::core designer::materials
  PRIVATE_DEPS nlohmann_json::nlohmann_json)
# Where the shipped templates are found when DESIGNER_TEMPLATES is not set.
target_compile_definitions(designer_dem PRIVATE DESIGNER_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
