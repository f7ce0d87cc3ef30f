#include "designer/mesh/MeshFiles.hpp"

#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <fmt/format.h>
#include <assimp/Exporter.hpp>
#include <assimp/Importer.hpp>

#include <cmath>
#include <cstdio>
#include <memory>
#include <stdexcept>

#include "designer/core/Text.hpp"

namespace designer::mesh {
namespace {

struct FormatInfo {
  MeshFormat format;
  std::string_view name;
  std::string_view extension;
  std::string_view assimp_id;  // assimp exporter id
  double unit;                 // m per file unit
};

constexpr FormatInfo kFormats[] = {
    {MeshFormat::stl, "stl", ".stl", "stl", 1e-3}, {MeshFormat::obj, "obj", ".obj", "objnomtl", 1e-3},
    {MeshFormat::ply, "ply", ".ply", "ply", 1e-3}, {MeshFormat::gltf, "gltf", ".gltf", "gltf2", 1.0},
    {MeshFormat::glb, "glb", ".glb", "glb2", 1.0}, {MeshFormat::threemf, "3mf", ".3mf", "3mf", 1e-3},
};

const FormatInfo& info(MeshFormat format) {
  for (const auto& entry : kFormats) {
    if (entry.format == format) return entry;
  }
  throw std::logic_error("unknown mesh format");
}

void write_ascii_stl(const TriangleMesh& mesh, const std::string& name, const std::filesystem::path& path) {
  std::string text;
  text.reserve(mesh.triangles.size() * 260 + 64);
  text += fmt::format("solid {}\n", name);
  const double scale = 1e3;  // m -> mm
  for (const auto& t : mesh.triangles) {
    const auto& a = mesh.vertices[t[0]];
    const auto& b = mesh.vertices[t[1]];
    const auto& c = mesh.vertices[t[2]];
    const double ux = b[0] - a[0], uy = b[1] - a[1], uz = b[2] - a[2];
    const double vx = c[0] - a[0], vy = c[1] - a[1], vz = c[2] - a[2];
    double nx = uy * vz - uz * vy, ny = uz * vx - ux * vz, nz = ux * vy - uy * vx;
    const double length = std::sqrt(nx * nx + ny * ny + nz * nz);
    if (length > 0) nx /= length, ny /= length, nz /= length;
    text += fmt::format("facet normal {:.6e} {:.6e} {:.6e}\n outer loop\n", nx, ny, nz);
    for (const auto* p : {&a, &b, &c}) {
      text += fmt::format("  vertex {:.6f} {:.6f} {:.6f}\n", (*p)[0] * scale, (*p)[1] * scale, (*p)[2] * scale);
    }
    text += " endloop\nendfacet\n";
  }
  text += fmt::format("endsolid {}\n", name);
  core::write_file_atomic(path, text);
}

}  // namespace

std::optional<MeshFormat> parse_mesh_format(std::string_view name) {
  for (const auto& entry : kFormats) {
    if (entry.name == name) return entry.format;
  }
  return std::nullopt;
}

std::string_view format_name(MeshFormat format) {
  return info(format).name;
}
std::string_view extension(MeshFormat format) {
  return info(format).extension;
}

void write_mesh(const TriangleMesh& mesh, MeshFormat format, const std::string& name,
                const std::filesystem::path& path) {
  if (format == MeshFormat::stl) {
    write_ascii_stl(mesh, name, path);
    return;
  }
  const double scale = 1.0 / info(format).unit;
  // aiScene owns and frees everything attached to it.
  auto scene = std::make_unique<aiScene>();
  // The mesh hangs on a child of the root: assimp's 3MF exporter writes only child nodes.
  scene->mRootNode = new aiNode("root");
  auto* node = new aiNode(name);
  node->mParent = scene->mRootNode;
  node->mNumMeshes = 1;
  node->mMeshes = new unsigned int[1]{0};
  scene->mRootNode->mNumChildren = 1;
  scene->mRootNode->mChildren = new aiNode* [1] { node };
  scene->mNumMaterials = 1;
  scene->mMaterials = new aiMaterial* [1] { new aiMaterial() };
  scene->mNumMeshes = 1;
  auto* out = new aiMesh();
  scene->mMeshes = new aiMesh* [1] { out };
  out->mName = name;
  out->mMaterialIndex = 0;
  out->mPrimitiveTypes = aiPrimitiveType_TRIANGLE;
  out->mNumVertices = static_cast<unsigned>(mesh.vertices.size());
  out->mVertices = new aiVector3D[mesh.vertices.size()];
  for (size_t v = 0; v < mesh.vertices.size(); ++v) {
    const auto& p = mesh.vertices[v];
    out->mVertices[v] = aiVector3D(static_cast<ai_real>(p[0] * scale), static_cast<ai_real>(p[1] * scale),
                                   static_cast<ai_real>(p[2] * scale));
  }
  out->mNumFaces = static_cast<unsigned>(mesh.triangles.size());
  out->mFaces = new aiFace[mesh.triangles.size()];
  for (size_t t = 0; t < mesh.triangles.size(); ++t) {
    out->mFaces[t].mNumIndices = 3;
    out->mFaces[t].mIndices = new unsigned int[3]{mesh.triangles[t][0], mesh.triangles[t][1], mesh.triangles[t][2]};
  }
  Assimp::Exporter exporter;
  const auto temporary = path.parent_path() / (".tmp-" + path.filename().string());
  if (exporter.Export(scene.get(), std::string(info(format).assimp_id), temporary.string()) != AI_SUCCESS) {
    throw std::runtime_error(fmt::format("cannot write {}: {}", path.string(), exporter.GetErrorString()));
  }
  if (format == MeshFormat::gltf) {
    // The .gltf refers to its buffer by file name; keep the pair's names matching.
    const auto bin = temporary;
    auto temporary_bin = bin;
    temporary_bin.replace_extension(".bin");
    auto final_bin = path;
    final_bin.replace_extension(".bin");
    if (std::filesystem::exists(temporary_bin)) std::filesystem::rename(temporary_bin, final_bin);
    // Rewrite the buffer reference from the temporary name to the final one.
    std::string text = core::read_text_file(temporary, "gltf");
    const std::string from = temporary_bin.filename().string(), to = final_bin.filename().string();
    for (size_t at = text.find(from); at != std::string::npos; at = text.find(from, at + to.size())) {
      text.replace(at, from.size(), to);
    }
    core::write_file_atomic(path, text);
    std::filesystem::remove(temporary);
    return;
  }
  std::filesystem::rename(temporary, path);
}

TriangleMesh read_mesh(const std::filesystem::path& path) {
  Assimp::Importer importer;
  const aiScene* scene =
      importer.ReadFile(path.string(), aiProcess_Triangulate | aiProcess_JoinIdenticalVertices | aiProcess_DropNormals);
  if (scene == nullptr) {
    throw std::runtime_error(fmt::format("cannot read {}: {}", path.string(), importer.GetErrorString()));
  }
  double unit = 1e-3;
  const std::string ext = path.extension().string();
  for (const auto& entry : kFormats) {
    if (entry.extension == ext) unit = entry.unit;
  }
  TriangleMesh mesh;
  for (unsigned m = 0; m < scene->mNumMeshes; ++m) {
    const aiMesh* in = scene->mMeshes[m];
    const auto base = static_cast<std::uint32_t>(mesh.vertices.size());
    for (unsigned v = 0; v < in->mNumVertices; ++v) {
      mesh.vertices.push_back({in->mVertices[v].x * unit, in->mVertices[v].y * unit, in->mVertices[v].z * unit});
    }
    for (unsigned f = 0; f < in->mNumFaces; ++f) {
      if (in->mFaces[f].mNumIndices != 3) continue;
      mesh.triangles.push_back(
          {base + in->mFaces[f].mIndices[0], base + in->mFaces[f].mIndices[1], base + in->mFaces[f].mIndices[2]});
    }
  }
  return mesh;
}

}  // namespace designer::mesh
