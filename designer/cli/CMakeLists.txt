add_executable(designer main.cpp ExportCommand.cpp BenchCommand.cpp ParamsCommand.cpp StudyOptions.cpp)
target_link_libraries(designer PRIVATE designer::core designer::params designer::geometry designer::mesh
                                       designer::report CLI11::CLI11)
designer_warnings(designer)
# The executable: build/<preset>/bin/designer.
set_target_properties(designer PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
