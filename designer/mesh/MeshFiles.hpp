#pragma once
// Mesh files. STL is written by us in ASCII (LIGGGHTS reads no binary STL) in mm; the other
// formats go through assimp. Units: mm in every format except glTF/GLB, whose
// specification fixes metres.

#include <filesystem>
#include <optional>
#include <string>
#include <string_view>

#include "designer/mesh/TriangleMesh.hpp"

namespace designer::mesh {

enum class MeshFormat { stl, obj, ply, gltf, glb, threemf };

/// "stl", "obj", "ply", "gltf", "glb", "3mf"; nullopt for anything else.
[[nodiscard]] std::optional<MeshFormat> parse_mesh_format(std::string_view name);
[[nodiscard]] std::string_view format_name(MeshFormat format);
/// File extension including the dot.
[[nodiscard]] std::string_view extension(MeshFormat format);

/// Writes the mesh in `format`; `name` becomes the solid/mesh name inside the file.
/// Throws std::runtime_error naming the file on failure.
void write_mesh(const TriangleMesh& mesh, MeshFormat format, const std::string& name,
                const std::filesystem::path& path);

/// Reads any format assimp knows, joining identical vertices; coordinates are converted
/// to metres by the extension's unit rule above.
[[nodiscard]] TriangleMesh read_mesh(const std::filesystem::path& path);

}  // namespace designer::mesh
