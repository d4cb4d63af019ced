// Which surface samples of a model the camera can see, given the direction it looks from: a part with
// cavities, pins or ribs hides much of its own camera-facing surface behind itself, and a sample it
// hides is no evidence either way. Computed once per model (compile()), looked up per pose.
#pragma once

#include "binpick/core/geometry.hpp"
#include "binpick/core/mesh.hpp"
#include "verify.hpp"

#include <Eigen/Core>

#include <array>
#include <cstdint>
#include <vector>

namespace binpick::recognition {

/// Samples of a model seen from a fixed set of directions (object frame, unit, pointing from the
/// object towards the viewer): for each, the samples facing it that no other part of the mesh hides
/// (an orthographic z-buffer of the mesh along the direction), grouped for depth_support().
class ViewSamples {
 public:
  ViewSamples() = default;
  /// `directions` spread evenly over the sphere (Fibonacci points); `cell` m is the z-buffer's
  /// resolution and `tolerance` m how far below the nearest surface a sample still counts as seen.
  ViewSamples(const TriangleMesh& mesh, const SurfaceSamples& all, int directions, double cell, double tolerance);

  [[nodiscard]] bool empty() const { return sets_.empty(); }
  [[nodiscard]] int size() const { return static_cast<int>(sets_.size()); }
  /// The direction nearest to `d_O` (unit; any direction is fine), through a cube-map table.
  [[nodiscard]] int nearest(const Eigen::Vector3d& d_O) const;
  /// The direction a camera at the origin of C sees a model posed at X_CO from: towards the camera
  /// from the model point `centre_O`, in the object frame.
  [[nodiscard]] static Eigen::Vector3d view_direction(const Pose& X_CO, const Eigen::Vector3d& centre_O);
  [[nodiscard]] const SurfaceSamples& seen_from(int k) const { return sets_[static_cast<std::size_t>(k)]; }
  [[nodiscard]] const Eigen::Vector3d& direction(int k) const { return directions_[static_cast<std::size_t>(k)]; }

 private:
  static constexpr int kCubeCells = 24;  ///< per cube-face side of the nearest-direction table
  std::vector<Eigen::Vector3d> directions_;
  std::vector<SurfaceSamples> sets_;
  std::vector<std::uint16_t> table_;  ///< 6 faces × kCubeCells² nearest-direction indices
  [[nodiscard]] static std::size_t cube_index(const Eigen::Vector3d& d);
};

/// `count` unit vectors spread evenly over the sphere (a Fibonacci lattice), deterministic.
std::vector<Eigen::Vector3d> sphere_directions(int count);

/// For each sample of `all`, whether it is seen from direction `d_O`: it faces d_O and no part of the
/// mesh lies more than `tolerance` above it along d_O (orthographic z-buffer at `cell` m).
std::vector<char> seen_along(const TriangleMesh& mesh, const SurfaceSamples& all, const Eigen::Vector3d& d_O, double cell,
                             double tolerance);

}  // namespace binpick::recognition
