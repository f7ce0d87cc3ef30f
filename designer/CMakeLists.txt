# One library per module; the arrows of docs/architecture.md are these link lines.
add_subdirectory(core)
add_subdirectory(params)
add_subdirectory(mesh)
add_subdirectory(geometry)
add_subdirectory(report)
add_subdirectory(dem)
add_subdirectory(engine)
add_subdirectory(cli)
