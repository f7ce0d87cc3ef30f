add_executable(designer main.cpp ExportCommand.cpp BenchCommand.cpp ParamsCommand.cpp DoctorCommand.cpp StudyOptions.cpp CaseOptions.cpp SweepOptions.cpp
                        MaterialsCommand.cpp CalibrateCommand.cpp SimulateCommand.cpp SweepCommand.cpp
                        EstimateCommand.cpp OptimizeCommand.cpp ConvergeCommand.cpp)
target_link_libraries(designer PRIVATE designer::core designer::params designer::geometry designer::mesh
                                       designer::report designer::dem designer::materials
                                       designer::calibrate designer::conveying designer::jobs designer::study designer::estimate
                                       designer::optimize CLI11::CLI11)
designer_warnings(designer)
# The engine is built first: designer doctor and the simulations need it.
add_dependencies(designer liggghts_engine)
# The executable: build/<preset>/bin/designer.
set_target_properties(designer PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
