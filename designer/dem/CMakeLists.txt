designer_module(dem
  SOURCES Engine.cpp Case.cpp Checkpoints.cpp MaterialBlock.cpp Runner.cpp Table.cpp
  PUBLIC_DEPS designer::core designer::materials
  PRIVATE_DEPS nlohmann_json::nlohmann_json)
# Where the shipped templates are found when DESIGNER_TEMPLATES is not set.
target_compile_definitions(designer_dem PRIVATE DESIGNER_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# The engine's sources as this build compiles them (docs/engine.md): the Debian version and
# checksum in fetch_source.sh, the flags in engine/CMakeLists.txt, our patches and model
# files. Their hash is part of every case's fingerprint, so that a run folder made by another
# engine build is not re-used for this one. A changed file re-runs the configure step.
file(GLOB DESIGNER_ENGINE_INPUTS CONFIGURE_DEPENDS
     ${PROJECT_SOURCE_DIR}/designer/engine/patches/*.patch ${PROJECT_SOURCE_DIR}/designer/engine/src/*)
list(SORT DESIGNER_ENGINE_INPUTS)
list(PREPEND DESIGNER_ENGINE_INPUTS ${PROJECT_SOURCE_DIR}/designer/engine/CMakeLists.txt
     ${PROJECT_SOURCE_DIR}/designer/engine/fetch_source.sh)
set(engine_inputs_text "")
foreach(input IN LISTS DESIGNER_ENGINE_INPUTS)
  file(SHA256 ${input} input_hash)
  file(RELATIVE_PATH input_name ${PROJECT_SOURCE_DIR} ${input})
  string(APPEND engine_inputs_text "${input_name} ${input_hash}\n")
endforeach()
string(SHA256 engine_source_hash "${engine_inputs_text}")
string(SUBSTRING ${engine_source_hash} 0 16 engine_source_hash)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${DESIGNER_ENGINE_INPUTS})
set_source_files_properties(Engine.cpp PROPERTIES COMPILE_DEFINITIONS DESIGNER_ENGINE_SOURCE_HASH="${engine_source_hash}")
