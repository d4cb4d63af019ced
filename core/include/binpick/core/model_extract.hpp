// Automatic object-model extraction from a triangle mesh (paper §2): planar faces with covering
// rectangles, fitted cylinders, the ordered pair table, a tight boundary box and the symmetry group.
#pragma once

#include "binpick/core/mesh.hpp"
#include "binpick/core/object_model.hpp"

#include <Eigen/Core>

#include <string>
#include <vector>

namespace binpick {

/// Tolerances of the extraction. Lengths in metres, angles in radians.
struct ModelExtractParams {
  double angle_tol = 0.01;          ///< normals of one planar face differ at most this much
  double distance_tol = 1e-4;       ///< vertices of one planar face lie this close to its plane
  double min_plane_area = 1e-5;     ///< smaller planar faces are not recognition features
  double min_plane_width = 2e-3;    ///< narrower faces (covering rectangle) are not features either
  double smooth_angle = 0.6;        ///< largest crease between two facets of one tessellated cylinder
  double cylinder_axis_tol = 0.05;  ///< facet normals of a cylinder are within this of ⊥ to its axis
  double cylinder_fit_tol = 0.01;   ///< vertex distance from the fitted circle, relative to the radius
  int min_cylinder_facets = 3;      ///< fewer facets do not make a cylinder
  double min_cylinder_area = 1e-5;
  double min_cylinder_span = 0.5;  ///< rad: facet normals must sweep at least this far about the axis
  // Coplanar faces that a groove, slot, chamfer or tessellation seam splits are one feature when
  // their planes agree and they come this close in the plane (models/README.md says why).
  double coplanar_angle = 0.02;   ///< rad between the normals
  double coplanar_offset = 5e-4;  ///< m: every vertex of the smaller face lies this close to the larger's plane
  double coplanar_gap = 3e-3;     ///< m: largest gap between the faces, measured in their plane
  // Fillets are not cylinders: a range finder fits neither their radius nor their narrow bands.
  double min_cylinder_radius = 5e-3;  ///< m: recognition's cylinder fit rejects smaller radii
  /// m: smallest extent across the axis (arc width radius × min(span, π)) and along it (length):
  /// normals over recognition's 7-pixel window (~8 mm at 1 m, fx 800) do not turn across less.
  double min_cylinder_width = 8e-3;
  // A symmetry "up to small details", as BOP declares the symmetries of T-LESS: most of the
  // surface maps onto itself, and no detail moves farther than a pose error evaluation accepts.
  double symmetry_tol = 0.02;              ///< surface distance allowed for a symmetry, relative to the diameter
  double symmetry_inlier_fraction = 0.97;  ///< samples that must map within symmetry_tol (details: at most 3 %)
  double symmetry_max_deviation = 0.1;     ///< every sample maps this close (× diameter; MSSD's correctness bound)
  int max_symmetry_fold = 64;              ///< n-fold rotations tested about an axis of equal inertia
  double density = 1000.0;                 ///< kg/m³: mass = density × enclosed volume
  double max_diameter = 2.0;               ///< m: a larger part is taken to be in the wrong units
  double min_diameter = 1e-3;              ///< m: a smaller part is taken to be in the wrong units
};

/// Features of a mesh and which triangles produced them (same order as the features).
struct MeshFeatures {
  std::vector<PlanarFeature> planes;          ///< sorted by area, largest first
  std::vector<CylindricalFeature> cylinders;  ///< sorted by area, largest first
  std::vector<std::vector<int>> plane_triangles;
  std::vector<std::vector<int>> cylinder_triangles;
  int small_faces = 0;           ///< planar faces below min_plane_area or min_plane_width (not features)
  double small_face_area = 0.0;  ///< their total area
  int merged_faces = 0;          ///< coplanar faces joined to a larger one (not counted as features of their own)
  int fillets = 0;               ///< cylinder-like patches below min_cylinder_radius or min_cylinder_width (not features)
  double fillet_area = 0.0;      ///< their total area
};

/// Symmetry group of a shape about `center_O`: p ↦ R (p - c) + c maps the surface onto itself.
struct SymmetryGroup {
  std::vector<Eigen::Matrix3d> rotations;                       ///< identity first; for a revolution axis: identity + flips
  Eigen::Vector3d continuous_axis_O = Eigen::Vector3d::Zero();  ///< zero when there is none
  Eigen::Vector3d center_O = Eigen::Vector3d::Zero();
};

/// Clusters edge-connected, coplanar triangles into planar faces (seeded from the largest
/// triangle, deterministic) and groups smoothly-joined facets whose normals are all ⊥ to one axis
/// and whose vertices lie on one circle into cylinders. Cylinders of a radius below
/// min_cylinder_radius, or narrower or shorter than min_cylinder_width (fillets, chamfer bands,
/// patches of a torus), are no feature, and neither are their facets; faces on one plane (coplanar_angle, coplanar_offset) that
/// come within coplanar_gap of each other in it are one planar feature, whose area is the sum of theirs and whose rectangle
/// covers them all. Degenerate triangles are skipped.
MeshFeatures extract_features(const TriangleMesh& mesh, const ModelExtractParams& params = {});

/// Min-area rectangle (rotating calipers over the 2-D convex hull) of `points_O` projected into
/// the plane of `plane`; sets rect_center_O, rect_axis_u_O, rect_axis_v_O (n = u × v), half sizes.
void fit_covering_rectangle(PlanarFeature& plane, const std::vector<Eigen::Vector3d>& points_O);

/// All ordered pairs (i, j), i ≠ j, of non-ignored features (planes first, then cylinders) with
/// the angle between their directions (normals, axes). k features give k(k-1) pairs.
std::vector<FeaturePair> make_pair_table(const std::vector<PlanarFeature>& planes,
                                         const std::vector<CylindricalFeature>& cylinders);

/// Tight oriented box of the mesh: the smallest volume over candidate frames — each of the six
/// largest face normals and the three largest cylinder axes as one box axis (the other two from the min-area
/// rectangle of the vertices projected along it: exact when the optimum has a face flush with
/// one of those faces, as for castings and machined parts), plus the principal axes (PCA).
OrientedBox tight_boundary_box(const TriangleMesh& mesh, const std::vector<PlanarFeature>& planes,
                               const std::vector<CylindricalFeature>& cylinders);

/// Rotations about the area centroid mapping the mesh surface onto itself. Candidates come from
/// pairs of equal planar faces and from the principal axes of the surface's second moment (snapped
/// to a cylinder axis or face normal within 0.1 rad; 180° flips; n-fold and continuous rotations
/// about an axis of equal inertia); each is accepted when symmetry_inlier_fraction of the sample
/// points (spread evenly over the surface) map within symmetry_tol × diameter of the surface and
/// all of them within symmetry_max_deviation × diameter (symmetric up to small details); rotations
/// closer than 2π / max_symmetry_fold are one; the accepted set is closed under composition.
/// `diameter` 0 = computed from the mesh.
SymmetryGroup detect_symmetries(const TriangleMesh& mesh, const std::vector<PlanarFeature>& planes,
                                const std::vector<CylindricalFeature>& cylinders, const ModelExtractParams& params = {},
                                double diameter = 0.0);

/// Checks a mesh and removes what cannot be used: throws InputError("<name>: ...") for no
/// triangles, an out-of-range index, a non-finite vertex, no non-degenerate triangle, or a size
/// outside [min_diameter, max_diameter] (wrong units; the message suggests the scale). Degenerate
/// (zero-area or collinear) triangles are dropped with a warning; an open (non-watertight) mesh
/// gets a warning. Warnings go to spdlog and, when given, to `warnings`.
TriangleMesh validate_mesh(TriangleMesh mesh, const std::string& name, const ModelExtractParams& params = {},
                           std::vector<std::string>* warnings = nullptr);

/// The whole model from a mesh in metres: validate_mesh, features, pair table, boundary box,
/// symmetries, mass (density × volume; for an open mesh the volume is approximate), diameter.
/// No grasp points, no convex parts, no ignore flags (a model file adds them, model_io.hpp).
ObjectModel extract_model(TriangleMesh mesh, const std::string& name, const ModelExtractParams& params = {},
                          std::vector<std::string>* warnings = nullptr);

/// Recomputes model.pairs after ignore flags or features changed.
void rebuild_pair_table(ObjectModel& model);

/// A physics body needs a closed mesh (to decompose or hull) or explicit convex parts. Returns
/// false and sets *why (when given) to a one-line reason naming the model.
bool usable_as_dynamic_body(const ObjectModel& model, std::string* why = nullptr);

/// Number of non-ignored features (planes + cylinders): pair table size is k(k-1).
int usable_feature_count(const ObjectModel& model);

}  // namespace binpick
