designer_module(materials
  SOURCES Material.cpp
  PUBLIC_DEPS designer::core
  PRIVATE_DEPS fmt::fmt tomlplusplus::tomlplusplus)
# Where the shipped material library is found when DESIGNER_MATERIALS is not set.
target_compile_definitions(designer_materials PRIVATE DESIGNER_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
