# All dependencies come from Debian 12 packages (scripts/setup installs them).
find_package(fmt 9 REQUIRED)
find_package(tomlplusplus 3 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 2 REQUIRED)
find_package(CGAL 5 REQUIRED)
find_package(assimp 5 REQUIRED)
find_package(Threads REQUIRED)

# Debian's libgmsh-dev ships no CMake config: find the header and library.
find_path(GMSH_INCLUDE_DIR gmsh.h REQUIRED)
find_library(GMSH_LIBRARY gmsh REQUIRED)
add_library(gmsh::gmsh UNKNOWN IMPORTED)
set_target_properties(gmsh::gmsh PROPERTIES IMPORTED_LOCATION ${GMSH_LIBRARY}
                                            INTERFACE_INCLUDE_DIRECTORIES ${GMSH_INCLUDE_DIR})
