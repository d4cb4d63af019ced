// The convex parts a physics body is built from: the model's own convex parts, else a convex
// decomposition of its mesh (HACD from Bullet's extras when available, else one convex hull).
#pragma once

#include "binpick/core/mesh.hpp"
#include "binpick/core/object_model.hpp"

#include <vector>

namespace binpick::sim {

struct DecompositionParams {
  int min_clusters = 2;     ///< HACD stops merging at this many parts
  int max_parts = 12;       ///< more parts than this: merge on down to max_parts (physics cost)
  double concavity = 0.03;  ///< HACD concavity as a fraction of the bounding-box diagonal
  int max_vertices_per_hull = 64;
  int max_triangles = 1500;  ///< larger meshes are vertex-clustered down first (HACD cost)
};

/// Approximate convex decomposition of a closed mesh: each part is an outward convex hull.
/// Falls back to a single hull (spdlog warning) when HACD is not built in or fails.
/// Throws InputError when the mesh has no triangles.
std::vector<TriangleMesh> decompose_convex(const TriangleMesh& mesh, const std::string& what,
                                           const DecompositionParams& params = {});

/// The convex parts for `model`: its convex_parts (each re-hulled, so any point set works), else
/// decompose_convex(model.mesh) when `decompose`, else InputError naming the model.
std::vector<TriangleMesh> physics_parts(const ObjectModel& model, bool decompose);

/// True when this build has HACD.
bool have_hacd();

}  // namespace binpick::sim
