// The three layouts of World::populate (heap, paper-sim, explicit).
#include "binpick/core/error.hpp"
#include "binpick/sim/stable_poses.hpp"
#include "bullet_conversions.hpp"
#include "world_impl.hpp"

#include <Eigen/Geometry>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>

namespace binpick::sim {

using sim_detail::to_eigen;

namespace {

/// Uniform rotation (Shoemake's subgroup algorithm) from three uniforms.
Eigen::Matrix3d uniform_rotation(Rng& rng) {
  const double u1 = uniform01(rng), u2 = uniform01(rng), u3 = uniform01(rng);
  const double a = std::sqrt(1.0 - u1), b = std::sqrt(u1);
  const Eigen::Quaterniond q(b * std::cos(2 * M_PI * u3), a * std::sin(2 * M_PI * u2), a * std::cos(2 * M_PI * u2),
                             b * std::sin(2 * M_PI * u3));
  return q.normalized().toRotationMatrix();
}

double uniform(Rng& rng, double lo, double hi) { return lo + (hi - lo) * uniform01(rng); }

std::string bin_text(const BinParams& bin) {
  return std::to_string(bin.inner_size.x()) + " x " + std::to_string(bin.inner_size.y()) + " x " +
         std::to_string(bin.inner_size.z()) + " m";
}

/// Object ids in spec order: spec 0's count, then spec 1's, ...
std::vector<int> models_in_id_order(const Scene& scene) {
  std::vector<int> out;
  for (std::size_t s = 0; s < scene.objects.size(); ++s)
    out.insert(out.end(), static_cast<std::size_t>(scene.objects[s].count), static_cast<int>(s));
  return out;
}

}  // namespace

SettleReport World::Impl::populate_heap(Rng& rng) {
  const std::vector<int> order = models_in_id_order(scene);
  const Eigen::Vector3d in = scene.bin.inner_size;
  const std::string where = scene.source.empty() ? "scene '" + scene.name + "'" : scene.source.string();
  // A random pile packs at roughly half the solid's density; more than that cannot stay inside.
  double total_volume = 0.0;
  for (int m : order) total_volume += shapes[static_cast<std::size_t>(m)].volume;
  const double bin_volume = in.prod();
  require_input(total_volume <= 0.5 * bin_volume, where + ": " + std::to_string(order.size()) + " objects of total volume " +
                                                      std::to_string(total_volume) + " m^3 do not fit a bin of " +
                                                      bin_text(scene.bin) + " (" + std::to_string(bin_volume) +
                                                      " m^3): expected at most half the bin volume");
  for (int m : order) {
    const double r = shapes[static_cast<std::size_t>(m)].bounding_radius;
    require_input(2.0 * r < std::min(in.x(), in.y()), where + ": model '" + models[static_cast<std::size_t>(m)].name +
                                                          "' (bounding diameter " + std::to_string(2 * r) +
                                                          " m) does not fit the bin floor " + bin_text(scene.bin) +
                                                          ": expected a larger bin");
  }
  for (std::size_t i = 0; i < order.size(); ++i) bodies.push_back(Body{static_cast<int>(i), order[i], nullptr, Pose::Identity()});

  SettleReport report;
  const double t0 = time;
  const DropParams& d = scene.drop;
  const double gap = 0.005;
  int total_steps = 0;
  const auto advance = [&](int n) {
    for (int s = 0; s < n; ++s) {
      step();
      ++total_steps;
      remove_escaped(report.left_bin);
    }
  };
  // Bodies already in the world as world boxes (conservative: the compound's box, with margin).
  const auto occupied = [&] {
    std::vector<std::pair<Eigen::Vector3d, Eigen::Vector3d>> boxes;
    for (const auto& b : bodies) {
      if (!b.rigid) continue;
      btVector3 lo, hi;
      b.rigid->getAabb(lo, hi);
      boxes.emplace_back(to_eigen(lo), to_eigen(hi));
    }
    return boxes;
  };
  // Streamed spawn: every object starts at rest with the bottom of its box at `base` (one layer),
  // and when that layer is full the world steps until the bodies below have fallen out of it. A
  // layered spawn (stacking layers up to a metre above the bin) gives impacts of 4-5 m/s, i.e.
  // 2 cm of travel per step: thin parts then sink deep into each other and stay interlocked.
  const double fall_chunk = 0.025;    // s stepped when the spawn layer is full
  const double max_layer_wait = 1.0;  // s: then the pile reaches the layer; stack above it
  for (std::size_t first = 0; first < order.size(); first += static_cast<std::size_t>(d.wave_size)) {
    const std::size_t last = std::min(order.size(), first + static_cast<std::size_t>(d.wave_size));
    // Above both the drop height and the pile so far: collision-free with the pile by construction.
    const double base = std::max(d.drop_height, pile_top() + gap);
    double highest = base;
    // Once the layer stayed full for max_layer_wait, the rest of the wave stacks (no more waits).
    bool stack = false;
    for (std::size_t i = first; i < last; ++i) {
      const ModelShape& shape = shapes[static_cast<std::size_t>(order[i])];
      const double r = shape.bounding_radius;
      bool placed = false;
      double waited = 0.0;
      while (!placed) {
        stack = stack || waited >= max_layer_wait;
        const auto boxes = occupied();
        for (int layer = 0; layer < (stack ? 20 : 1) && !placed; ++layer) {
          for (int attempt = 0; attempt < 40 && !placed; ++attempt) {
            const Eigen::Matrix3d R_WB = uniform_rotation(rng);
            // The box of the rotated hull about the centre of mass, exact for this orientation.
            Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e9), hi = Eigen::Vector3d::Constant(-1e9);
            for (const auto& p_O : shape.points_O) {
              const Eigen::Vector3d p = R_WB * (shape.X_BO * p_O);
              lo = lo.cwiseMin(p);
              hi = hi.cwiseMax(p);
            }
            const double m = d.margin + gap;
            const auto span = [&](double half_in, double l, double h) {
              // Centre range keeping the box inside the bin footprint (centred when it is wider).
              const double a = -half_in - l + m, b = half_in - h - m;
              return a <= b ? std::make_pair(a, b) : std::make_pair(0.5 * (a + b), 0.5 * (a + b));
            };
            const auto [x0, x1] = span(0.5 * in.x(), lo.x(), hi.x());
            const auto [y0, y1] = span(0.5 * in.y(), lo.y(), hi.y());
            const Eigen::Vector3d c(uniform(rng, x0, x1), uniform(rng, y0, y1), base - lo.z() + m + layer * (2.0 * r + gap));
            const Eigen::Vector3d box_lo = c + lo - Eigen::Vector3d::Constant(m), box_hi = c + hi + Eigen::Vector3d::Constant(m);
            const bool free = std::none_of(boxes.begin(), boxes.end(), [&](const auto& b) {
              return (box_lo.array() <= b.second.array()).all() && (b.first.array() <= box_hi.array()).all();
            });
            if (!free) continue;
            highest = std::max(highest, c.z());
            // Place the centre of mass at c: X_WO = X_WB * X_BO.
            Pose X_WB = Pose::Identity();
            X_WB.linear() = R_WB;
            X_WB.translation() = c;
            spawn(static_cast<int>(i), X_WB * shape.X_BO);
            placed = true;
          }
        }
        if (placed || stack) break;
        const int n = static_cast<int>(std::ceil(fall_chunk / d.time_step));
        advance(n);
        waited += n * d.time_step;
      }
      if (!placed) {
        ++report.overflow;
        spdlog::warn("{}: object {} could not be spawned collision-free above the bin; skipped", where, i);
      }
    }
    if (last == order.size()) break;
    // Let the wave fall to the pile before the next one: free-fall time from the highest spawn.
    const double fall = std::sqrt(2.0 * std::max(0.0, highest) / 9.81) + 0.15;
    advance(static_cast<int>(std::ceil(fall / d.time_step)));
  }
  SettleReport final_report = settle();
  final_report.left_bin.insert(final_report.left_bin.end(), report.left_bin.begin(), report.left_bin.end());
  std::sort(final_report.left_bin.begin(), final_report.left_bin.end());
  final_report.overflow = report.overflow;
  final_report.steps += total_steps;
  final_report.settle_time = time - t0;
  return final_report;
}

SettleReport World::Impl::populate_paper_sim(Rng& rng) {
  const std::vector<int> order = models_in_id_order(scene);
  const Eigen::Vector3d in = scene.bin.inner_size;
  const std::string where = scene.source.empty() ? "scene '" + scene.name + "'" : scene.source.string();
  std::vector<std::vector<RestingPose>> rests(shapes.size());
  std::vector<std::vector<Eigen::Vector3d>> outline(shapes.size());
  for (std::size_t m = 0; m < shapes.size(); ++m) {
    rests[m] = stable_resting_poses(shapes[m].points_O, shapes[m].X_OB.translation());
    require_input(!rests[m].empty(),
                  where + ": model '" + models[m].name + "' has no statically stable resting pose: expected a solid model");
    // The footprint covers the hull and the boundary box (what planning and the tests see).
    outline[m] = shapes[m].points_O;
    const OrientedBox& box = models[m].boundary_box;
    if ((box.half_extents.array() > 0).all()) {
      for (int c = 0; c < 8; ++c) {
        const Eigen::Vector3d corner((c & 1 ? 1 : -1) * box.half_extents.x(), (c & 2 ? 1 : -1) * box.half_extents.y(),
                                     (c & 4 ? 1 : -1) * box.half_extents.z());
        outline[m].push_back(box.X_AB * corner);
      }
    }
  }
  // One object per cell of a grid over the floor (cells >= N, near-square cells): top-view
  // footprints are disjoint by construction, so only self-occlusion hides faces from above.
  const int n = static_cast<int>(order.size());
  int cols = 1, rows = 1;
  while (cols * rows < n) {
    if (in.x() / (cols + 1) >= in.y() / (rows + 1))
      ++cols;
    else
      ++rows;
  }
  const Eigen::Vector2d cell(in.x() / cols, in.y() / rows);
  std::vector<int> cells(static_cast<std::size_t>(cols * rows));
  for (std::size_t c = 0; c < cells.size(); ++c) cells[c] = static_cast<int>(c);
  for (std::size_t c = cells.size(); c > 1; --c) {  // Fisher-Yates with the scene's stream
    const auto k = static_cast<std::size_t>(uniform01(rng) * static_cast<double>(c));
    std::swap(cells[c - 1], cells[std::min(k, c - 1)]);
  }
  const double gap = 0.004;  // half the clearance between neighbours and to the wall
  for (int i = 0; i < n; ++i) {
    const std::size_t m = static_cast<std::size_t>(order[static_cast<std::size_t>(i)]);
    const int c = cells[static_cast<std::size_t>(i)];
    const Eigen::Vector2d cell_lo(-0.5 * in.x() + (c % cols) * cell.x() + gap, -0.5 * in.y() + (c / cols) * cell.y() + gap);
    const Eigen::Vector2d cell_hi = cell_lo + cell - Eigen::Vector2d::Constant(2 * gap);
    double total_weight = 0.0;
    for (const auto& r : rests[m]) total_weight += r.weight;
    bool placed = false;
    // Random stable pose and yaw first; when the cell is tight, yaws on a 5° grid.
    for (int attempt = 0; attempt < 200 && !placed; ++attempt) {
      double pick = uniform01(rng) * total_weight;
      std::size_t k = 0;
      while (k + 1 < rests[m].size() && pick >= rests[m][k].weight) pick -= rests[m][k++].weight;
      if (attempt >= 100) k = static_cast<std::size_t>(attempt - 100) % rests[m].size();
      const double yaw = attempt < 50 ? uniform(rng, 0.0, 2.0 * M_PI) : (attempt % 36) * M_PI / 36.0;
      Pose X_WO = Pose::Identity();
      X_WO.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix() * rests[m][k].R_WO;
      Eigen::Vector2d lo = Eigen::Vector2d::Constant(1e9), hi = Eigen::Vector2d::Constant(-1e9);
      for (const auto& p : outline[m]) {
        const Eigen::Vector3d q = X_WO.linear() * p;
        lo = lo.cwiseMin(q.head<2>());
        hi = hi.cwiseMax(q.head<2>());
      }
      const Eigen::Vector2d room_lo = cell_lo - lo;
      const Eigen::Vector2d room_hi = cell_hi - hi;
      if ((room_lo.array() > room_hi.array()).any()) continue;
      const Eigen::Vector2d xy(uniform(rng, room_lo.x(), room_hi.x()), uniform(rng, room_lo.y(), room_hi.y()));
      // Half a millimetre above the floor: resting, not interpenetrating.
      X_WO.translation() = Eigen::Vector3d(xy.x(), xy.y(), rests[m][k].origin_height + 0.0005);
      bodies.push_back(Body{i, order[static_cast<std::size_t>(i)], nullptr, X_WO});
      spawn(i, X_WO);
      placed = true;
    }
    require_input(placed, where + ": layout paper-sim placed only " + std::to_string(i) + " of " + std::to_string(n) +
                              " objects apart on a bin floor of " + bin_text(scene.bin) + " (" + std::to_string(cols) + " x " +
                              std::to_string(rows) + " cells): expected fewer objects or a larger bin");
  }
  return settle();
}

SettleReport World::Impl::populate_explicit() {
  const std::string where = scene.source.empty() ? "scene '" + scene.name + "'" : scene.source.string();
  require_input(!scene.drop.placed.empty(),
                where + ": key 'drop.placed' is empty: expected at least one placed object for layout explicit");
  for (std::size_t i = 0; i < scene.drop.placed.size(); ++i) {
    const PlacedObject& p = scene.drop.placed[i];
    bodies.push_back(Body{static_cast<int>(i), p.spec, nullptr, p.X_WO});
    spawn(static_cast<int>(i), p.X_WO);
  }
  return settle();
}

}  // namespace binpick::sim
