// Mesh import through assimp (wrapped here: no assimp type leaves this file) and STL/OBJ export.
#include "binpick/core/error.hpp"
#include "binpick/core/mesh.hpp"

#include <assimp/Importer.hpp>
#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <functional>

#include "binpick/core/file_util.hpp"

namespace binpick {
namespace {

void collect(const aiScene* scene, const aiNode* node, const aiMatrix4x4& parent, TriangleMesh& out) {
  const aiMatrix4x4 X = parent * node->mTransformation;
  for (unsigned m = 0; m < node->mNumMeshes; ++m) {
    const aiMesh* mesh = scene->mMeshes[node->mMeshes[m]];
    const int base = static_cast<int>(out.vertices.size());
    for (unsigned v = 0; v < mesh->mNumVertices; ++v) {
      const aiVector3D p = X * mesh->mVertices[v];
      out.vertices.emplace_back(p.x, p.y, p.z);
    }
    for (unsigned f = 0; f < mesh->mNumFaces; ++f) {
      const aiFace& face = mesh->mFaces[f];
      if (face.mNumIndices != 3) continue;  // points and lines carry no surface
      out.triangles.emplace_back(base + static_cast<int>(face.mIndices[0]), base + static_cast<int>(face.mIndices[1]),
                                 base + static_cast<int>(face.mIndices[2]));
    }
  }
  for (unsigned c = 0; c < node->mNumChildren; ++c) collect(scene, node->mChildren[c], X, out);
}

}  // namespace

TriangleMesh load_mesh(const std::filesystem::path& path, double scale) {
  const std::string name = path.string();
  require_input(std::isfinite(scale) && scale > 0, name + ": mesh scale must be a positive number, got " + std::to_string(scale));
  std::error_code ec;
  require_input(std::filesystem::is_regular_file(path, ec), name + ": mesh file not found");
  Assimp::Importer importer;
  std::string ext = path.extension().string();
  for (auto& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  require_input(!ext.empty() && importer.IsExtensionSupported(ext),
                name + ": unknown mesh format '" + ext + "' (expected STL, OBJ, PLY, DAE or another format assimp reads)");
  // COLLADA declares its own unit (<unit meter="0.001">), which assimp applies; keep the file's
  // axes as they are (z up, like ours) instead of assimp's conversion to y up.
  importer.SetPropertyBool(AI_CONFIG_IMPORT_COLLADA_IGNORE_UP_DIRECTION, true);
  const aiScene* scene = importer.ReadFile(name, aiProcess_Triangulate | aiProcess_JoinIdenticalVertices | aiProcess_SortByPType);
  if (scene == nullptr || scene->mRootNode == nullptr) {
    std::string why = importer.GetErrorString();
    for (auto& c : why)
      if (c == '\n' || c == '\r') c = ' ';
    throw InputError(name + ": assimp could not import the mesh: " + (why.empty() ? "unknown error" : why));
  }
  TriangleMesh mesh;
  collect(scene, scene->mRootNode, aiMatrix4x4(), mesh);
  require_input(!mesh.triangles.empty(), name + ": mesh has no triangles");
  for (auto& v : mesh.vertices) {
    require_input(v.allFinite(), name + ": mesh has a non-finite vertex coordinate");
    v *= scale;
  }
  const Aabb box = mesh.bounding_box();
  mesh.weld(1e-9 * std::max(1.0, box.size().maxCoeff()));
  require_input(!mesh.triangles.empty(), name + ": every triangle of the mesh is degenerate");
  return mesh;
}

void save_stl(const TriangleMesh& mesh, const std::filesystem::path& path) {
  write_atomically(path, [&](std::ostream& os) {
    char header[80] = {};
    std::strncpy(header, "binpick binary STL", sizeof(header) - 1);
    os.write(header, 80);
    const auto n = static_cast<std::uint32_t>(mesh.triangles.size());
    os.write(reinterpret_cast<const char*>(&n), 4);
    for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
      float data[12];
      const Eigen::Vector3d nrm = mesh.face_normal(t);
      for (int k = 0; k < 3; ++k) data[k] = static_cast<float>(nrm[k]);
      for (int c = 0; c < 3; ++c)
        for (int k = 0; k < 3; ++k) data[3 + 3 * c + k] = static_cast<float>(mesh.vertices[mesh.triangles[t][c]][k]);
      os.write(reinterpret_cast<const char*>(data), sizeof(data));
      const std::uint16_t attr = 0;
      os.write(reinterpret_cast<const char*>(&attr), 2);
    }
  });
}

void save_obj(const TriangleMesh& mesh, const std::filesystem::path& path) {
  write_atomically(path, [&](std::ostream& os) {
    os.precision(9);
    os << "# binpick OBJ, metres\n";
    for (const auto& v : mesh.vertices) os << "v " << v.x() << ' ' << v.y() << ' ' << v.z() << '\n';
    for (const auto& f : mesh.triangles) os << "f " << f[0] + 1 << ' ' << f[1] + 1 << ' ' << f[2] + 1 << '\n';
  });
}

}  // namespace binpick
