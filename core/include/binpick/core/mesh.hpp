// Triangle meshes: the value type, measurements, and file I/O (assimp import, STL/OBJ export).
// Units: metres in memory; a file in millimetres is loaded with scale 0.001.
#pragma once

#include "binpick/core/geometry.hpp"

#include <Eigen/Core>

#include <filesystem>
#include <string>
#include <vector>

namespace binpick {

/// An indexed triangle mesh. Invariant: every index in `triangles` is < vertices.size().
/// Triangles are counter-clockwise seen from outside (outward normals).
struct TriangleMesh {
  std::vector<Eigen::Vector3d> vertices;
  std::vector<Eigen::Vector3i> triangles;

  [[nodiscard]] bool empty() const { return triangles.empty(); }
  /// Unit normal of triangle t (zero vector for a degenerate triangle).
  [[nodiscard]] Eigen::Vector3d face_normal(std::size_t t) const;
  [[nodiscard]] double face_area(std::size_t t) const;
  [[nodiscard]] double area() const;
  /// Signed volume (positive for a closed, outward-oriented mesh).
  [[nodiscard]] double volume() const;
  /// Centroid of the enclosed solid (requires a closed mesh; falls back to the area centroid).
  [[nodiscard]] Eigen::Vector3d centroid() const;
  [[nodiscard]] Aabb bounding_box() const;
  /// Every edge shared by exactly two triangles with opposite orientation.
  [[nodiscard]] bool is_watertight() const;
  /// Largest distance between two vertices (the object diameter used by BOP metrics).
  [[nodiscard]] double diameter() const;
  /// The mesh with every vertex mapped by X.
  [[nodiscard]] TriangleMesh transformed(const Pose& X) const;
  /// Appends `other` (indices shifted).
  void append(const TriangleMesh& other);
  /// Merges vertices closer than `tolerance` (STL files store each triangle separately).
  void weld(double tolerance);
};

/// Loads a mesh with assimp (STL, OBJ, PLY, DAE, ...), multiplies vertices by `scale`, welds
/// duplicate vertices. Throws InputError naming the file when the file is missing, the format is
/// unknown, assimp fails, or the mesh has no triangles or non-finite vertices.
TriangleMesh load_mesh(const std::filesystem::path& path, double scale = 1.0);

/// Writes a binary STL (temporary file + rename). Throws InputError when the folder is not writable.
void save_stl(const TriangleMesh& mesh, const std::filesystem::path& path);
/// Writes a Wavefront OBJ (temporary file + rename).
void save_obj(const TriangleMesh& mesh, const std::filesystem::path& path);

/// A box mesh centred at the origin with the given half extents (12 outward triangles).
TriangleMesh make_box_mesh(const Eigen::Vector3d& half_extents);

}  // namespace binpick
