#include "binpick/app/images.hpp"

#include "bitmap_font.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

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

namespace {

constexpr Rgb kDetected{255, 255, 255}, kPossible{140, 140, 140}, kKnown{80, 220, 80}, kTarget{255, 150, 0}, kBin{70, 130, 230};
constexpr Rgb kInk{20, 20, 20}, kPaper{255, 255, 255}, kStrip{235, 235, 235};

constexpr int kCapHeight = 7;            // glyph rows above the baseline
constexpr int kLine = kGlyphHeight + 3;  // text line pitch, unscaled

/// One legend entry: a box outline in `swatch` (none for plain text), then `text`.
struct LegendItem {
  bool has_swatch = false;
  Rgb swatch;
  std::string text;
};

int item_width(const LegendItem& item, int scale) {
  return (item.has_swatch ? (kCapHeight + 3) * scale : 0) + text_width(item.text, scale);
}

void draw_item(RgbImage& image, int x, int y, const LegendItem& item, int scale) {
  if (item.has_swatch) {
    const int side = kCapHeight * scale;
    fill_rect(image, x, y, x + side, y + side, Rgb{60, 60, 60});
    const Rgb c = item.swatch;
    for (int t = 0; t < side; ++t)
      for (int w = 0; w < scale; ++w) {
        image.set(x + t, y + w, c.r, c.g, c.b);
        image.set(x + t, y + side - 1 - w, c.r, c.g, c.b);
        image.set(x + w, y + t, c.r, c.g, c.b);
        image.set(x + side - 1 - w, y + t, c.r, c.g, c.b);
      }
    x += (kCapHeight + 3) * scale;
  }
  draw_text(image, x, y, item.text, kInk, scale);
}

/// Lays the items out left to right from row `y`, wrapping before `width`; draws them when
/// `image` is given. Returns the number of lines used.
int flow_legend(RgbImage* image, int y, int width, const std::vector<LegendItem>& items, int scale) {
  const int margin = 4 * scale, gap = 8 * scale;
  int x = margin, lines = items.empty() ? 0 : 1;
  for (const LegendItem& item : items) {
    const int w = item_width(item, scale);
    if (x > margin && x + w > width - margin) {
      x = margin;
      ++lines;
    }
    if (image != nullptr) draw_item(*image, x, y + (lines - 1) * kLine * scale, item, scale);
    x += w + gap;
  }
  return lines;
}

/// `top` with its legend drawn in a strip below it.
RgbImage with_legend(const RgbImage& top, const std::vector<LegendItem>& items, int scale) {
  const int lines = flow_legend(nullptr, 0, top.width, items, scale);
  RgbImage out(top.width, top.height + lines * kLine * scale + 6 * scale, kStrip.r);
  std::copy(top.rgb.begin(), top.rgb.end(), out.rgb.begin());
  (void)flow_legend(&out, top.height + 4 * scale, top.width, items, scale);
  return out;
}

}  // namespace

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
  int counts[4] = {0, 0, 0, 0};  // reliable, uncertain, known, bin
  for (const auto& box : env.boxes) {
    if (box.kind == BoxKind::kReliable) ++counts[0];
    if (box.kind == BoxKind::kUncertain) ++counts[1];
    if (box.kind == BoxKind::kKnown) ++counts[2];
    if (box.kind == BoxKind::kBin) ++counts[3];
  }
  // Bin walls (not the floor, which would frame the whole image) first, then uncertain, so that
  // reliable boxes draw on top.
  for (const auto& box : env.boxes)
    if (box.kind == BoxKind::kBin && box.source != 0) draw_box(image, camera, box.box_W, kBin.r, kBin.g, kBin.b);
  for (const auto& box : env.boxes)
    if (box.kind == BoxKind::kUncertain) draw_box(image, camera, box.box_W, kPossible.r, kPossible.g, kPossible.b);
  for (const auto& box : env.boxes) {
    if (box.kind == BoxKind::kReliable) draw_box(image, camera, box.box_W, kDetected.r, kDetected.g, kDetected.b);
    if (box.kind == BoxKind::kKnown) draw_box(image, camera, box.box_W, kKnown.r, kKnown.g, kKnown.b);
  }
  const bool target = plan != nullptr && plan->found;
  if (target)
    for (const auto& box : env.boxes)
      if (box.kind == BoxKind::kReliable && box.source == plan->target)
        draw_box(image, camera, box.box_W, kTarget.r, kTarget.g, kTarget.b);

  // What the colours mean, below the image.
  std::vector<LegendItem> items;
  if (counts[0] > 0 || counts[2] == 0)
    items.push_back({true, kDetected, "detected (" + std::to_string(result.detected.size()) + ")"});
  if (counts[1] > 0 || !result.possible.empty())
    items.push_back({true, kPossible,
                     "possible (" + std::to_string(result.possible.size()) + " objects, " + std::to_string(counts[1]) +
                         (counts[1] == 1 ? " box)" : " boxes)")});
  if (counts[2] > 0) items.push_back({true, kKnown, "known (" + std::to_string(counts[2]) + ")"});
  if (target) items.push_back({true, kTarget, "target"});
  if (counts[3] > 0) items.push_back({true, kBin, "bin"});
  items.push_back(
      {false,
       {},
       "tints: " + std::to_string(result.stats.planes) + " planes, " + std::to_string(result.stats.cylinders) + " cylinders"});
  items.push_back({false, {}, "gray: depth, near = bright"});
  const RgbImage out = with_legend(image, items, image.width >= 600 ? 2 : 1);
  write_png_rgb(out, path);
}

void write_hough_png(const std::filesystem::path& path, const std::vector<recognition::HoughCell>& cells, int model) {
  // Three panels with room for tick labels (left, below) and a title (above), then a legend strip.
  const int panel = 300, left = 48, right = 14, top = 28, below = 44;
  const int cell_w = left + panel + right;
  RgbImage image(3 * cell_w, top + panel + below, kPaper.r);
  int max_votes = 1, high_cells = 0, shown = 0;
  for (const auto& c : cells)
    if (model < 0 || c.model == model) {
      max_votes = std::max(max_votes, c.votes);
      ++shown;
      if (c.high) ++high_cells;
    }
  const int axes[3][2] = {{0, 1}, {0, 2}, {1, 2}};
  const char* names[3] = {"rx", "ry", "rz"};
  for (int k = 0; k < 3; ++k) {
    const int x0 = k * cell_w + left, y0 = top;
    const std::string h = names[axes[k][0]], v = names[axes[k][1]];
    const std::string title = v + " against " + h + " (rad)";
    draw_text(image, x0 + (panel - text_width(title, 2)) / 2, 5, title, kInk, 2);
    // frame, and axes through the origin (the identity rotation)
    for (int t = 0; t <= panel; ++t) {
      image.set(x0 + t, y0, 0, 0, 0);
      image.set(x0 + t, y0 + panel, 0, 0, 0);
      image.set(x0, y0 + t, 0, 0, 0);
      image.set(x0 + panel, y0 + t, 0, 0, 0);
      image.set(x0 + t, y0 + panel / 2, 210, 210, 210);
      image.set(x0 + panel / 2, y0 + t, 210, 210, 210);
    }
    // ticks at -pi, 0, pi on both axes
    const char* tick_text[3] = {"-pi", "0", "pi"};
    for (int t = 0; t < 3; ++t) {
      const int at = t * panel / 2;
      for (int d = 1; d <= 4; ++d) {
        image.set(x0 + at, y0 + panel + d, 0, 0, 0);
        image.set(x0 - d, y0 + panel - at, 0, 0, 0);
      }
      const int w = text_width(tick_text[t]);
      draw_text(image, std::clamp(x0 + at - w / 2, x0 - left + 1, x0 + panel + right - w - 1), y0 + panel + 7, tick_text[t],
                kInk);
      draw_text(image, x0 - 6 - w, y0 + panel - at - kCapHeight / 2, tick_text[t], kInk);
    }
    draw_text(image, x0 + (panel - text_width(h, 2)) / 2, y0 + panel + 7 + kGlyphHeight + 2, h, kInk, 2);
    draw_text_up(image, x0 - left + 2, y0 + (panel - text_width(v, 2)) / 2, v, kInk, 2);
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
  const std::vector<LegendItem> items = {
      {true, Rgb{220, 30, 30}, "cell of a high peak (" + std::to_string(high_cells) + ")"},
      {true, Rgb{120, 120, 120}, "other voted cell (" + std::to_string(shown - high_cells) + ")"},
      {false, {}, "orientation = rotation vector; square side grows with votes (most: " + std::to_string(max_votes) + ")"}};
  const RgbImage out = with_legend(image, items, 2);
  write_png_rgb(out, path);
}

}  // namespace binpick::app
