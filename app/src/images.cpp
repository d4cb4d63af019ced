#include "binpick/app/images.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace binpick::app {

RgbImage depth_to_gray(const DepthImage& depth) {
  const auto [lo, hi] = depth.finite_range();
  RgbImage out(depth.width, depth.height);
  const float span = hi > lo ? hi - lo : 1.0f;
  for (int v = 0; v < depth.height; ++v)
    for (int u = 0; u < depth.width; ++u) {
      const float d = depth.at(u, v);
      if (!std::isfinite(d)) {
        out.set(u, v, 10, 10, 40);
        continue;
      }
      const auto g = static_cast<std::uint8_t>(40 + 150.0 * (hi - d) / span);
      out.set(u, v, g, g, g);
    }
  return out;
}

void draw_box(RgbImage& image, const Camera& camera, const OrientedBox& box_W, std::uint8_t r, std::uint8_t g, std::uint8_t b) {
  const Pose X_CW = camera.X_WC.inverse();
  Eigen::Vector2d px[8];
  bool ok[8];
  for (int i = 0; i < 8; ++i) {
    const Eigen::Vector3d c((i & 1 ? 1 : -1) * box_W.half_extents.x(), (i & 2 ? 1 : -1) * box_W.half_extents.y(),
                            (i & 4 ? 1 : -1) * box_W.half_extents.z());
    const Eigen::Vector3d p_C = X_CW * (box_W.X_AB * c);
    ok[i] = p_C.z() > 1e-3;
    px[i] = ok[i] ? camera.intrinsics.project(p_C) : Eigen::Vector2d::Zero();
  }
  const int edges[12][2] = {{0, 1}, {2, 3}, {4, 5}, {6, 7}, {0, 2}, {1, 3}, {4, 6}, {5, 7}, {0, 4}, {1, 5}, {2, 6}, {3, 7}};
  for (const auto& e : edges)
    if (ok[e[0]] && ok[e[1]]) draw_line(image, px[e[0]].x(), px[e[0]].y(), px[e[1]].x(), px[e[1]].y(), r, g, b);
}

void write_overlay_png(const std::filesystem::path& path, const DepthImage& depth, const Camera& camera, const Environment& env,
                       const recognition::RecognitionResult& result, const PickPlan* plan) {
  RgbImage image = depth_to_gray(depth);
  // Feature regions tinted so a reader sees what recognition segmented.
  const auto& f = result.features;
  if (f.width == image.width && f.height == image.height && f.region.size() == image.rgb.size() / 3) {
    for (int v = 0; v < image.height; ++v)
      for (int u = 0; u < image.width; ++u) {
        const int region = f.region[static_cast<std::size_t>(v) * f.width + u];
        if (region < 0) continue;
        auto* p = &image.rgb[(static_cast<std::size_t>(v) * image.width + u) * 3];
        const unsigned h = static_cast<unsigned>(region) * 2654435761u;
        p[0] = static_cast<std::uint8_t>((p[0] + (h & 0xff)) / 2);
        p[1] = static_cast<std::uint8_t>((p[1] + ((h >> 8) & 0xff)) / 2);
        p[2] = static_cast<std::uint8_t>((p[2] + ((h >> 16) & 0xff)) / 2);
      }
  }
  // Uncertain first so reliable boxes draw on top.
  for (const auto& box : env.boxes)
    if (box.kind == BoxKind::kUncertain) draw_box(image, camera, box.box_W, 140, 140, 140);
  for (const auto& box : env.boxes) {
    if (box.kind == BoxKind::kReliable) draw_box(image, camera, box.box_W, 255, 255, 255);
    if (box.kind == BoxKind::kKnown) draw_box(image, camera, box.box_W, 80, 220, 80);
  }
  if (plan != nullptr && plan->found)
    for (const auto& box : env.boxes)
      if (box.kind == BoxKind::kReliable && box.source == plan->target) draw_box(image, camera, box.box_W, 255, 150, 0);
  write_png_rgb(image, path);
}

void write_hough_png(const std::filesystem::path& path, const std::vector<recognition::HoughCell>& cells, int model) {
  const int panel = 300, margin = 10;
  RgbImage image(3 * panel + 4 * margin, panel + 2 * margin, 255);
  int max_votes = 1;
  for (const auto& c : cells)
    if (model < 0 || c.model == model) max_votes = std::max(max_votes, c.votes);
  const int axes[3][2] = {{0, 1}, {0, 2}, {1, 2}};
  for (int k = 0; k < 3; ++k) {
    const int x0 = margin + k * (panel + margin), y0 = margin;
    // frame and axes through the origin (the identity rotation)
    for (int t = 0; t <= panel; ++t) {
      image.set(x0 + t, y0, 0, 0, 0);
      image.set(x0 + t, y0 + panel, 0, 0, 0);
      image.set(x0, y0 + t, 0, 0, 0);
      image.set(x0 + panel, y0 + t, 0, 0, 0);
      image.set(x0 + t, y0 + panel / 2, 210, 210, 210);
      image.set(x0 + panel / 2, y0 + t, 210, 210, 210);
    }
    // Low-vote cells first, so peaks are drawn on top.
    std::vector<const recognition::HoughCell*> order;
    for (const auto& c : cells)
      if (model < 0 || c.model == model) order.push_back(&c);
    std::stable_sort(order.begin(), order.end(), [](auto* a, auto* b) { return a->votes < b->votes; });
    for (const auto* c : order) {
      const double a = c->rotation_vector[axes[k][0]], b = c->rotation_vector[axes[k][1]];
      const int cu = x0 + static_cast<int>(std::lround((a / M_PI + 1.0) * 0.5 * panel));
      const int cv = y0 + static_cast<int>(std::lround((1.0 - (b / M_PI + 1.0) * 0.5) * panel));
      const int half = 1 + static_cast<int>(std::lround(6.0 * std::sqrt(static_cast<double>(c->votes) / max_votes)));
      const std::uint8_t r = c->high ? 220 : 120, g = c->high ? 30 : 120, bl = c->high ? 30 : 120;
      for (int dv = -half; dv <= half; ++dv)
        for (int du = -half; du <= half; ++du) {
          const bool edge = std::abs(du) == half || std::abs(dv) == half;
          if (cu + du <= x0 || cu + du >= x0 + panel || cv + dv <= y0 || cv + dv >= y0 + panel) continue;
          if (edge)
            image.set(cu + du, cv + dv, 0, 0, 0);
          else
            image.set(cu + du, cv + dv, r, g, bl);
        }
    }
  }
  write_png_rgb(image, path);
}

}  // namespace binpick::app
