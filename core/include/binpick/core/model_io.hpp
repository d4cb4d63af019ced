// Model files (YAML): what a model is made of (mesh, scale, density or mass, convex parts, grasps,
// feature overrides) plus a record of everything extracted; reading, writing and describing them.
#pragma once

#include "binpick/core/model_extract.hpp"
#include "binpick/core/object_model.hpp"

#include <Eigen/Core>

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace binpick {

/// Selects extracted planes by normal (within angle_tol rad) and optionally offset (within
/// offset_tol m), and sets their ignore flag. A selector that matches nothing is an error.
struct PlaneOverride {
  Eigen::Vector3d normal_O = Eigen::Vector3d::UnitZ();
  std::optional<double> offset;
  double angle_tol = 0.02;
  double offset_tol = 1e-3;
  bool ignore = true;
};

/// Selects extracted cylinders by axis (either sense, within angle_tol rad) and optionally radius
/// (within radius_tol m), and sets their ignore flag. A selector that matches nothing is an error.
struct CylinderOverride {
  Eigen::Vector3d axis_O = Eigen::Vector3d::UnitZ();
  std::optional<double> radius;
  double angle_tol = 0.02;
  double radius_tol = 1e-3;
  bool ignore = true;
};

/// Extraction tolerances a model file declares under `extraction:` (models/README.md); an unset
/// key keeps the ModelExtractParams default.
struct ExtractionKeys {
  std::optional<double> coplanar_angle;       ///< rad, [0, 0.35]
  std::optional<double> coplanar_offset;      ///< m, [0, 0.005]
  std::optional<double> coplanar_gap;         ///< m, [0, 0.05]
  std::optional<double> min_cylinder_radius;  ///< m, [0, 0.1]
  std::optional<double> min_cylinder_width;   ///< m, [0, 0.1]
  std::optional<double> symmetry_tol;              ///< × diameter, [0, 0.1]
  std::optional<double> symmetry_inlier_fraction;  ///< [0.5, 1]
  std::optional<double> symmetry_max_deviation;    ///< × diameter, [0, 0.5]
  /// `params` with the declared keys applied.
  [[nodiscard]] ModelExtractParams applied_to(ModelExtractParams params) const;
};

/// The declared part of a model file. Paths are relative to the model file.
struct ModelFileSpec {
  std::string name;
  std::filesystem::path mesh;
  double scale = 1.0;                               ///< mesh units → metres (0.001 for a mesh in mm)
  std::optional<double> density;                    ///< kg/m³; exactly one of density and mass
  std::optional<double> mass;                       ///< kg
  std::vector<std::filesystem::path> convex_parts;  ///< closed convex meshes (same scale as mesh)
  std::vector<PlaneOverride> plane_overrides;
  std::vector<CylinderOverride> cylinder_overrides;
  std::vector<PlanarFeature> extra_planes;  ///< declared features added to the extracted ones
  std::vector<CylindricalFeature> extra_cylinders;
  std::vector<GraspPoint> grasps;
  ExtractionKeys extraction;
};

/// Parses a model file without loading its mesh. Throws InputError "<file>:<line>: <key>: ..."
/// for malformed YAML, unknown keys, missing or ill-typed values.
ModelFileSpec read_model_spec(const std::filesystem::path& model_yaml);

/// Loads the mesh and convex parts of `spec` (paths relative to `base_dir`), extracts the model,
/// applies overrides and declared features, grasps and mass. `source` names the model in messages.
ObjectModel build_model(const ModelFileSpec& spec, const std::filesystem::path& base_dir, const std::string& source,
                        const ModelExtractParams& params = {}, std::vector<std::string>* warnings = nullptr);

/// read_model_spec + build_model; when the file has an `extracted:` record it is checked
/// against the fresh extraction (feature counts and normals), so a stale file is an error.
ObjectModel load_model(const std::filesystem::path& model_yaml, const ModelExtractParams& params = {},
                       std::vector<std::string>* warnings = nullptr);

/// Writes `spec` (its extraction tolerances in full, defaults for unset keys) and the record of
/// `model` (features, pair table — its count only beyond 20000 pairs —, box, symmetries, mass,
/// diameter, recognizability with its warnings) as human-readable YAML, through a temporary file
/// and a rename. Deterministic: the same model gives the same bytes.
void write_model_file(const ObjectModel& model, const ModelFileSpec& spec, const std::filesystem::path& model_yaml);

/// A model file spec for a bare mesh (`binpick model MESH`): mesh path relative to the model
/// file's folder, given scale, default density.
ModelFileSpec spec_for_mesh(const std::filesystem::path& mesh, const std::filesystem::path& model_yaml, double scale = 1.0,
                            double density = 1000.0);

/// The table `binpick model MESH` prints: counts, areas, covered area vs mesh area, pair-table
/// size, symmetries, boundary box, mass, diameter, grasps, every feature, and the recognizability
/// (model_recognizability.hpp) with its warnings.
std::string describe_model(const ObjectModel& model);

/// Writes the project's own models (block, casting) with meshes, convex parts and model files
/// into `models_dir`/<name>/. Deterministic: regenerating gives byte-identical files.
void generate_project_models(const std::filesystem::path& models_dir);

/// The project's models in memory (as generate_project_models builds them): name, mesh, convex
/// parts and spec (mesh file names set as they are written).
struct GeneratedModel {
  std::string name;
  TriangleMesh mesh;
  std::vector<TriangleMesh> convex_parts;
  ModelFileSpec spec;
};
GeneratedModel make_block_model();
/// A closed prism along x (from -half_length to +half_length) over a simple counter-clockwise
/// profile in (y, z), caps triangulated by ear clipping: grooved, filleted or rounded test parts.
TriangleMesh make_prism_mesh(const std::vector<Eigen::Vector2d>& profile_yz, double half_length);
GeneratedModel make_casting_model();

}  // namespace binpick
