#pragma once
// Mesh files as edge models (core/edge_model.hpp): OBJ, PLY or STL, read with assimp
// (formats.md, "Edge model").
//
// Every mesh of the file goes into one model, with its node transforms applied; polygons
// are triangulated. Vertices are merged by exact position, across faces and meshes: an STL
// file stores each facet's corners apart, and assimp's own merging keeps two corners apart
// when their normals differ, so without this no edge would find the faces on both its
// sides. Coordinates are taken as they are: the tool frame, in mm. Triangles that the
// merging collapses, or that have no area, are dropped (they hide nothing, and have no
// normal). Built without assimp (OTRACK_HAS_ASSIMP undefined; CMake defines it where
// assimp is found), load_mesh_model throws a FileError saying so.

#include <filesystem>

#include <otrack/core/config.hpp>
#include <otrack/core/edge_model.hpp>
#include <otrack/io/errors.hpp>

namespace otrack {

// Whether this build reads mesh files.
#if defined(OTRACK_HAS_ASSIMP) && OTRACK_HAS_ASSIMP
inline constexpr bool kHasMeshFiles = true;
#else
inline constexpr bool kHasMeshFiles = false;
#endif

// The edge model of a mesh file: sharp edges where its faces bend by more than
// `sharp_angle_deg` (or an edge borders one face), the others smooth (silhouette) edges.
// mesh_path is left empty (the tool loader sets it as the tool file gives it). Throws
// FileError naming the file: missing, a directory or not a regular file, unreadable
// (assimp's reason), no triangles in it, a coordinate that is not finite; and
// std::invalid_argument for a sharp angle outside (0, 180).
OTRACK_INLINE EdgeModel load_mesh_model(const std::filesystem::path& path, double sharp_angle_deg = 30.0);

}  // namespace otrack

#if OTRACK_HEADER_DEFINITIONS
#include <otrack/io/detail/mesh_file_impl.hpp>
#endif
