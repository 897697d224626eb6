#pragma once
// The definitions behind otrack/io/mesh_file.hpp: inline in the header-only library, compiled
// once into otrack::compiled otherwise (core/config.hpp).

#include <array>
#include <cmath>
#include <cstddef>
#include <exception>
#include <filesystem>
#include <map>
#include <stdexcept>
#include <string>
#include <system_error>
#include <utility>
#include <vector>

#include <Eigen/Core>

#if defined(OTRACK_HAS_ASSIMP) && OTRACK_HAS_ASSIMP
#include <assimp/Importer.hpp>
#include <assimp/postprocess.h>
#include <assimp/scene.h>
#endif

#include <otrack/core/edge_model.hpp>
#include <otrack/io/errors.hpp>
#include <otrack/io/mesh_file.hpp>

namespace otrack {

OTRACK_INLINE EdgeModel load_mesh_model(const std::filesystem::path& path, double sharp_angle_deg) {
  if (!(sharp_angle_deg > 0.0 && sharp_angle_deg < 180.0))
    throw std::invalid_argument(
        detail::concat("otrack::load_mesh_model: sharp_angle_deg must be in (0, 180), got ", detail::number_text(sharp_angle_deg)));
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw FileError(path, "cannot open the mesh: no such file");
  if (std::filesystem::is_directory(path, ec)) throw FileError(path, "cannot open the mesh: is a directory");
  // Not a device or a pipe, which could block the reader (/dev/stdin) or never end (/dev/zero).
  if (!std::filesystem::is_regular_file(path, ec)) throw FileError(path, "cannot open the mesh: not a regular file");
#if defined(OTRACK_HAS_ASSIMP) && OTRACK_HAS_ASSIMP
  try {
    Assimp::Importer importer;
    // JoinIdenticalVertices merges only corners equal in every attribute (normals too), so
    // the positions are merged again below.
    const aiScene* scene = importer.ReadFile(
        path.string(), aiProcess_Triangulate | aiProcess_JoinIdenticalVertices | aiProcess_PreTransformVertices);
    if (scene == nullptr) throw FileError(path, detail::concat("cannot read the mesh: ", importer.GetErrorString()));
    if ((scene->mFlags & AI_SCENE_FLAGS_INCOMPLETE) != 0)
      throw FileError(path, "cannot read the mesh: assimp read only part of it");

    std::vector<Eigen::Vector3d> vertices;
    std::vector<std::array<int, 3>> triangles;
    std::map<std::array<double, 3>, int> by_position;  // -0 and +0 are one position
    std::size_t faces_seen = 0;
    for (unsigned m = 0; m < scene->mNumMeshes; ++m) {
      const aiMesh* mesh = scene->mMeshes[m];
      if (mesh == nullptr || mesh->mVertices == nullptr) continue;
      std::vector<int> merged(mesh->mNumVertices, -1);  // this mesh's vertex -> the model's
      const auto vertex = [&](unsigned i) {
        if (i >= mesh->mNumVertices)
          throw FileError(path, detail::concat("cannot read the mesh: a face names vertex ", std::to_string(i), " of ",
                                               std::to_string(mesh->mNumVertices)));
        if (merged[i] < 0) {
          const aiVector3D& p = mesh->mVertices[i];
          const std::array<double, 3> key{static_cast<double>(p.x), static_cast<double>(p.y), static_cast<double>(p.z)};
          if (!std::isfinite(key[0]) || !std::isfinite(key[1]) || !std::isfinite(key[2]))
            throw FileError(path, detail::concat("a vertex is not finite: (", detail::number_text(key[0]), ", ",
                                                 detail::number_text(key[1]), ", ", detail::number_text(key[2]), ")"));
          const auto [it, added] = by_position.try_emplace(key, static_cast<int>(vertices.size()));
          if (added) vertices.emplace_back(key[0], key[1], key[2]);
          merged[i] = it->second;
        }
        return merged[i];
      };
      for (unsigned f = 0; f < mesh->mNumFaces; ++f) {
        const aiFace& face = mesh->mFaces[f];
        if (face.mNumIndices != 3 || face.mIndices == nullptr) continue;  // points and lines
        ++faces_seen;
        const std::array<int, 3> t{vertex(face.mIndices[0]), vertex(face.mIndices[1]), vertex(face.mIndices[2])};
        if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2]) continue;  // collapsed by the merging
        const Eigen::Vector3d& p0 = vertices[static_cast<std::size_t>(t[0])];
        if ((vertices[static_cast<std::size_t>(t[1])] - p0).cross(vertices[static_cast<std::size_t>(t[2])] - p0).norm() < 1e-12)
          continue;  // no area (the edge model refuses such a triangle)
        triangles.push_back(t);
      }
    }
    if (triangles.empty())
      throw FileError(path, scene->mNumMeshes == 0 ? "no mesh in the file (assimp read nothing from it: is it a mesh file?)"
                            : faces_seen == 0      ? "no triangles in the mesh (points or lines only)"
                                                   : "no triangles in the mesh with an area");
    // Only the positions the triangles use were kept, so no vertex is left unused.
    return edge_model_from_mesh(std::move(vertices), std::move(triangles), sharp_angle_deg);
  } catch (const FileError&) {
    throw;
  } catch (const std::exception& e) {
    throw FileError(path, detail::concat("cannot read the mesh: ", e.what()));
  }
#else
  throw FileError(path,
                  "cannot read the mesh: this build of otrack has no assimp (apt-get install libassimp-dev, then "
                  "rebuild otrack); or give the edge model inline (vertices, faces)");
#endif
}

}  // namespace otrack
