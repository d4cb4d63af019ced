// Depth images on disk: 16-bit PNG (BOP depth_scale: mm per unit), camera JSON, PLY, colour maps.
#include "binpick/core/depth_image.hpp"

#include "binpick/core/error.hpp"
#include "binpick/core/file_util.hpp"
#include "binpick/core/png_io.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>

namespace binpick {

std::pair<float, float> DepthImage::finite_range() const {
  float lo = std::numeric_limits<float>::infinity(), hi = -lo;
  for (float d : depth)
    if (std::isfinite(d)) {
      lo = std::min(lo, d);
      hi = std::max(hi, d);
    }
  return {lo, hi};
}

std::size_t DepthImage::valid_count() const {
  return static_cast<std::size_t>(std::count_if(depth.begin(), depth.end(), [](float d) { return std::isfinite(d); }));
}

void write_depth_png(const DepthImage& image, const std::filesystem::path& path, double depth_scale_mm) {
  require_input(depth_scale_mm > 0 && std::isfinite(depth_scale_mm), path.string() + ": depth_scale must be positive");
  std::vector<std::uint16_t> pixels(image.depth.size(), 0);
  for (std::size_t i = 0; i < image.depth.size(); ++i) {
    const float d = image.depth[i];
    if (!std::isfinite(d) || d <= 0) continue;
    const double units = std::round(d * 1000.0 / depth_scale_mm);
    if (units > 65535.0)  // the message is built only when it is needed: this loop runs per pixel
      throw InputError(path.string() + ": depth " + std::to_string(d) + " m does not fit in 16 bits at depth_scale " +
                       std::to_string(depth_scale_mm) + " mm");
    pixels[i] = static_cast<std::uint16_t>(std::max(1.0, units));
  }
  write_png_gray16(image.width, image.height, pixels, path);
}

DepthImage read_depth_png(const std::filesystem::path& path, double depth_scale_mm) {
  require_input(depth_scale_mm > 0 && std::isfinite(depth_scale_mm), path.string() + ": depth_scale must be positive");
  int w = 0, h = 0;
  const auto pixels = read_png_gray16(path, w, h);
  DepthImage image(w, h);
  for (std::size_t i = 0; i < pixels.size(); ++i)
    if (pixels[i] != 0) image.depth[i] = static_cast<float>(pixels[i] * depth_scale_mm / 1000.0);
  return image;
}

void write_camera_json(const Camera& camera, double depth_scale_mm, const std::filesystem::path& path) {
  const auto& K = camera.intrinsics;
  nlohmann::ordered_json j;
  j["fx"] = K.fx;
  j["fy"] = K.fy;
  j["cx"] = K.cx;
  j["cy"] = K.cy;
  j["width"] = K.width;
  j["height"] = K.height;
  j["depth_scale"] = depth_scale_mm;
  std::vector<double> X(16);
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) X[4 * r + c] = camera.X_WC.matrix()(r, c);
  j["X_WC"] = X;
  write_atomically(path, [&](std::ostream& os) { os << j.dump(2) << '\n'; });
}

CameraFile read_camera_json(const std::filesystem::path& path) {
  const std::string name = path.string();
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(read_text_file(path));
  } catch (const nlohmann::json::parse_error& e) {
    throw InputError(name + ": invalid JSON (byte " + std::to_string(e.byte) + ")");
  }
  require_input(j.is_object(), name + ": expected a JSON object with fx, fy, cx, cy, width, height, depth_scale");
  static const char* known[] = {"fx", "fy", "cx", "cy", "width", "height", "depth_scale", "X_WC"};
  for (const auto& [key, value] : j.items()) {
    (void)value;
    require_input(std::find(std::begin(known), std::end(known), key) != std::end(known),
                  name + ": unknown key '" + key + "' (expected fx, fy, cx, cy, width, height, depth_scale, X_WC)");
  }
  auto number = [&](const char* key) {
    require_input(j.contains(key), name + ": missing key '" + std::string(key) + "'");
    require_input(j[key].is_number(), name + ": key '" + std::string(key) + "' must be a number");
    return j[key].get<double>();
  };
  CameraFile out;
  auto& K = out.camera.intrinsics;
  K.fx = number("fx");
  K.fy = number("fy");
  K.cx = number("cx");
  K.cy = number("cy");
  const double w = number("width"), h = number("height");
  require_input(w == std::floor(w) && h == std::floor(h), name + ": width and height must be integers");
  K.width = static_cast<int>(w);
  K.height = static_cast<int>(h);
  out.depth_scale_mm = j.contains("depth_scale") ? number("depth_scale") : 1.0;
  require_input(out.depth_scale_mm > 0, name + ": key 'depth_scale' must be positive (mm per depth unit)");
  K.validate(name);
  if (j.contains("X_WC")) {
    const auto& X = j["X_WC"];
    require_input(X.is_array() && X.size() == 16, name + ": key 'X_WC' must be 16 numbers (4x4 row-major)");
    Eigen::Matrix4d M;
    for (int i = 0; i < 16; ++i) {
      require_input(X[i].is_number(), name + ": key 'X_WC' must be 16 numbers (4x4 row-major)");
      M(i / 4, i % 4) = X[i].get<double>();
    }
    out.camera.X_WC.matrix() = M;
    require_input(is_valid_pose(out.camera.X_WC, 1e-4), name + ": key 'X_WC' is not a rigid transform");
  }
  return out;
}

DepthImage read_depth_with_camera(const std::filesystem::path& depth_png, const CameraFile& camera) {
  DepthImage image = read_depth_png(depth_png, camera.depth_scale_mm);
  const auto& K = camera.camera.intrinsics;
  require_input(image.width == K.width && image.height == K.height,
                depth_png.string() + ": image is " + std::to_string(image.width) + "x" + std::to_string(image.height) +
                    " but the camera says " + std::to_string(K.width) + "x" + std::to_string(K.height));
  return image;
}

void write_ply(const DepthImage& image, const Camera& camera, const std::filesystem::path& path, bool to_world) {
  const auto& K = camera.intrinsics;
  write_atomically(path, [&](std::ostream& os) {
    os << "ply\nformat ascii 1.0\ncomment binpick depth image, metres, " << (to_world ? "world" : "camera")
       << " frame\nelement vertex " << image.valid_count()
       << "\nproperty float x\nproperty float y\nproperty float z\nend_header\n";
    os.precision(7);
    for (int v = 0; v < image.height; ++v)
      for (int u = 0; u < image.width; ++u) {
        if (!image.valid(u, v)) continue;
        Eigen::Vector3d p = K.back_project(u, v, image.at(u, v));
        if (to_world) p = camera.X_WC * p;
        os << p.x() << ' ' << p.y() << ' ' << p.z() << '\n';
      }
  });
}

DepthImage read_ply_as_depth(const std::filesystem::path& path, const Camera& camera) {
  const std::string name = path.string();
  std::istringstream is(read_text_file(path));
  std::string line;
  require_input(std::getline(is, line) && line.rfind("ply", 0) == 0, name + ": not a PLY file");
  long long count = -1;
  bool ascii = false;
  std::vector<std::string> props;
  bool in_vertex = false;
  while (std::getline(is, line)) {
    std::istringstream ls(line);
    std::string word;
    ls >> word;
    if (word == "format") {
      std::string fmt;
      ls >> fmt;
      ascii = fmt == "ascii";
    } else if (word == "element") {
      std::string what;
      ls >> what;
      in_vertex = what == "vertex";
      if (in_vertex) ls >> count;
    } else if (word == "property" && in_vertex) {
      std::string type, pname;
      ls >> type >> pname;
      props.push_back(pname);
    } else if (word == "end_header") {
      break;
    }
  }
  require_input(ascii, name + ": only ASCII PLY is supported for point clouds");
  require_input(count >= 0, name + ": PLY has no vertex element");
  const auto find = [&](const char* p) {
    const auto it = std::find(props.begin(), props.end(), p);
    require_input(it != props.end(), name + ": PLY vertex has no '" + std::string(p) + "' property");
    return static_cast<int>(it - props.begin());
  };
  const int ix = find("x"), iy = find("y"), iz = find("z");
  const auto& K = camera.intrinsics;
  DepthImage image(K.width, K.height);
  std::vector<double> values(props.size());
  for (long long i = 0; i < count; ++i) {
    for (auto& value : values)
      require_input(static_cast<bool>(is >> value), name + ": PLY ends before vertex " + std::to_string(i));
    const Eigen::Vector3d p(values[ix], values[iy], values[iz]);
    if (!p.allFinite() || p.z() <= 0) continue;
    const Eigen::Vector2d uv = K.project(p);
    const int u = static_cast<int>(std::lround(uv.x())), v = static_cast<int>(std::lround(uv.y()));
    if (u < 0 || v < 0 || u >= K.width || v >= K.height) continue;
    float& d = image.at(u, v);
    if (!std::isfinite(d) || p.z() < d) d = static_cast<float>(p.z());
  }
  return image;
}

void write_depth_colormap_png(const DepthImage& image, const std::filesystem::path& path) {
  const auto [lo, hi] = image.finite_range();
  RgbImage out(image.width, image.height);
  const float span = hi > lo ? hi - lo : 1.0f;
  for (int v = 0; v < image.height; ++v)
    for (int u = 0; u < image.width; ++u) {
      const float d = image.at(u, v);
      if (!std::isfinite(d)) continue;
      // near = warm (red/yellow), far = cool (blue): a simple piecewise-linear "turbo-like" ramp
      const double t = 1.0 - (d - lo) / span;
      const double r = std::clamp(1.5 - std::abs(4.0 * t - 3.0), 0.0, 1.0);
      const double g = std::clamp(1.5 - std::abs(4.0 * t - 2.0), 0.0, 1.0);
      const double b = std::clamp(1.5 - std::abs(4.0 * t - 1.0), 0.0, 1.0);
      out.set(u, v, static_cast<std::uint8_t>(255 * r), static_cast<std::uint8_t>(255 * g), static_cast<std::uint8_t>(255 * b));
    }
  write_png_rgb(out, path);
}

void write_label_png(const LabelImage& image, const std::filesystem::path& path) {
  write_png_gray16(image.width, image.height, image.label, path);
}

}  // namespace binpick
