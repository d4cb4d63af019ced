// RangeFinder: input checks, the bin mesh, the back end choice, and the conversion of the camera
// pass's triangle ids into Frames (depth and normal from each triangle's plane).
#include "binpick/render/range_finder.hpp"

#include "binpick/core/error.hpp"
#include "binpick/core/hash.hpp"
#include "gl_renderer.hpp"
#include "sensor_model.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <string>
#include <unordered_map>

namespace binpick {

using render_detail::DrawItem;
using render_detail::GlRenderer;
using render_detail::IdPass;

const char* to_string(RenderBackend backend) { return backend == RenderBackend::kEgl ? "egl" : "osmesa"; }

bool render_backend_available(RenderBackend backend) {
#if BINPICK_HAVE_OSMESA
  return backend == RenderBackend::kOsMesa || backend == RenderBackend::kEgl;
#else
  return backend == RenderBackend::kEgl;
#endif
}

RenderBackend parse_render_backend(const char* value) {
  if (value == nullptr || *value == '\0')
    return render_backend_available(RenderBackend::kOsMesa) ? RenderBackend::kOsMesa : RenderBackend::kEgl;
  const std::string s(value);
  const char* const where = "environment variable BINPICK_RENDER_BACKEND: ";
  if (s != "osmesa" && s != "egl") throw InputError(where + std::string("expected osmesa or egl, got '") + s + "'");
  const RenderBackend backend = s == "egl" ? RenderBackend::kEgl : RenderBackend::kOsMesa;
  require_input(render_backend_available(backend), where + s + " is not in this build (built without OSMesa); use egl");
  return backend;
}

RenderBackend render_backend_from_environment() { return parse_render_backend(std::getenv("BINPICK_RENDER_BACKEND")); }

TriangleMesh make_bin_mesh(const BinParams& bin) {
  // A mesh bin is drawn as the physics sees it: the scene's mesh, scaled, at X_WB.
  if (!bin.mesh.empty()) return load_mesh(bin.mesh, bin.mesh_scale).transformed(bin.X_WB);
  const Eigen::Vector3d s = bin.inner_size;
  const double t = bin.wall_thickness;
  require_input(s.allFinite() && (s.array() > 0.0).all(), "bin.inner_size: expected three positive sizes (m)");
  require_input(std::isfinite(t) && t > 0.0, "bin.wall_thickness: expected a positive thickness (m), got " + std::to_string(t));
  const double ox = 0.5 * s.x() + t, oy = 0.5 * s.y() + t;
  TriangleMesh bin_mesh;
  auto add_box = [&](const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) {
    Pose X = Pose::Identity();
    X.translation() = 0.5 * (lo + hi);
    bin_mesh.append(make_box_mesh(0.5 * (hi - lo)).transformed(X));
  };
  add_box({-ox, -oy, -t}, {ox, oy, 0.0});                                 // floor, top face at z = 0
  add_box({-ox, -oy, 0.0}, {-0.5 * s.x(), oy, s.z()});                    // -x wall
  add_box({0.5 * s.x(), -oy, 0.0}, {ox, oy, s.z()});                      // +x wall
  add_box({-0.5 * s.x(), -oy, 0.0}, {0.5 * s.x(), -0.5 * s.y(), s.z()});  // -y wall
  add_box({-0.5 * s.x(), 0.5 * s.y(), 0.0}, {0.5 * s.x(), oy, s.z()});    // +y wall
  return bin_mesh;
}

struct RangeFinder::Impl {
  CameraIntrinsics K;
  std::unique_ptr<GlRenderer> gl;
  int bin_mesh = -1;
  std::vector<Aabb> boxes;  // per GL mesh, object frame
  bool draw_bin = true;
  mutable IdPass pass;                         // reused buffers
  mutable render_detail::EmitterView emitter;  // reused emitter buffer
  mutable std::vector<float> lone_z;           // reused lone-object depth

  // How many pixels an instance covers alone depends only on its mesh and its pose in the camera:
  // between two frames of a pick loop most objects have not moved (bit for bit), so their lone
  // renders are looked up instead of redrawn. Keyed by the exact bits of X_CO.
  struct AloneKey {
    int mesh = 0;
    double X_CO[12] = {};
    bool operator==(const AloneKey& o) const { return mesh == o.mesh && std::memcmp(X_CO, o.X_CO, sizeof(X_CO)) == 0; }
  };
  struct AloneKeyHash {
    std::size_t operator()(const AloneKey& k) const {
      return static_cast<std::size_t>(fnv1a(k.X_CO, sizeof(k.X_CO), fnv1a(&k.mesh, sizeof(k.mesh))));
    }
  };
  mutable std::unordered_map<AloneKey, std::size_t, AloneKeyHash> alone_pixels;
  static constexpr std::size_t kMaxAloneEntries = 4096;  // a bounded memo, not a leak over long runs
  // The same for whole silhouettes (a few kB each, so fewer of them).
  mutable std::unordered_map<AloneKey, Silhouette, AloneKeyHash> alone_masks;
  static constexpr std::size_t kMaxAloneMasks = 512;

  /// Keeps the silhouette of a lone render of `rect` (window depth z, empty = nothing drawn).
  std::unordered_map<AloneKey, Silhouette, AloneKeyHash>::iterator remember_silhouette(const AloneKey& key,
                                                                                       const render_detail::PixelRect& rect,
                                                                                       const std::vector<float>& z) const {
    Silhouette s;
    if (!z.empty()) {
      s = Silhouette{rect.x, rect.y, rect.width, rect.height, std::vector<std::uint8_t>(z.size())};
      for (std::size_t p = 0; p < z.size(); ++p) s.covered[p] = z[p] < 1.0f ? 1 : 0;
    }
    if (alone_masks.size() >= kMaxAloneMasks) alone_masks.clear();
    return alone_masks.insert_or_assign(key, std::move(s)).first;
  }

  AloneKey alone_key(const DrawItem& item, const Pose& X_CW) const {
    const Pose X_CO = X_CW * item.X_WO;
    AloneKey key;
    key.mesh = item.mesh;
    Eigen::Map<Eigen::Matrix3d>(key.X_CO) = X_CO.linear();
    Eigen::Map<Eigen::Vector3d>(key.X_CO + 9) = X_CO.translation();
    return key;
  }

  std::vector<DrawItem> items(const std::vector<RenderInstance>& instances, bool with_bin) const {
    std::vector<DrawItem> out;
    out.reserve(instances.size() + 1);
    if (with_bin) out.push_back({bin_mesh, 0, Pose::Identity()});
    for (std::size_t i = 0; i < instances.size(); ++i) {
      const RenderInstance& r = instances[i];
      const std::string where = "render: instance " + std::to_string(i);
      require_input(r.mesh >= 0 && r.mesh < gl->mesh_count() && r.mesh != bin_mesh,
                    where + ": mesh index " + std::to_string(r.mesh) + " was not returned by add_mesh");
      require_input(r.label >= 0 && r.label <= 65535, where + ": label must be in 0..65535, got " + std::to_string(r.label));
      require_input(is_valid_pose(r.X_WO), where + ": pose X_WO is not a finite rigid transform: " + to_string(r.X_WO));
      out.push_back({r.mesh, r.label, r.X_WO});
    }
    return out;
  }
};

namespace {

// Pixel rectangle covering the projection of an object's bounding box (whole image when a corner
// is behind the near plane), so a lone object is cleared, drawn and read only where it can be.
render_detail::PixelRect screen_bounds(const Aabb& box_O, const Pose& X_CO, const CameraIntrinsics& K) {
  const render_detail::PixelRect full{0, 0, K.width, K.height};
  double umin = 1e300, umax = -1e300, vmin = 1e300, vmax = -1e300;
  for (int c = 0; c < 8; ++c) {
    const Eigen::Vector3d corner((c & 1) ? box_O.max.x() : box_O.min.x(), (c & 2) ? box_O.max.y() : box_O.min.y(),
                                 (c & 4) ? box_O.max.z() : box_O.min.z());
    const Eigen::Vector3d p = X_CO * corner;
    if (p.z() <= render_detail::kNear) return full;
    const Eigen::Vector2d q = K.project(p);
    umin = std::min(umin, q.x());
    umax = std::max(umax, q.x());
    vmin = std::min(vmin, q.y());
    vmax = std::max(vmax, q.y());
  }
  const int x0 = std::clamp(static_cast<int>(std::floor(umin)) - 1, 0, K.width);
  const int x1 = std::clamp(static_cast<int>(std::ceil(umax)) + 2, 0, K.width);
  const int y0 = std::clamp(static_cast<int>(std::floor(vmin)) - 1, 0, K.height);
  const int y1 = std::clamp(static_cast<int>(std::ceil(vmax)) + 2, 0, K.height);
  return {x0, y0, x1 - x0, y1 - y0};
}

void check_camera_pose(const Pose& X_WC) {
  require_input(is_valid_pose(X_WC), "render: camera pose X_WC is not a finite rigid transform: " + to_string(X_WC));
}

}  // namespace

RangeFinder::RangeFinder(const CameraIntrinsics& intrinsics, const BinParams& bin, RenderBackend backend)
    : impl_(std::make_unique<Impl>()) {
  intrinsics.validate("camera.intrinsics");
  // Beyond this the per-frame buffers (~40 bytes a pixel) stop being a camera and become a bug.
  require_input(static_cast<long long>(intrinsics.width) * intrinsics.height <= 8192LL * 8192LL,
                "camera.intrinsics: image of " + std::to_string(intrinsics.width) + "x" + std::to_string(intrinsics.height) +
                    " exceeds 64 Mpixel");
  const TriangleMesh bin_mesh = make_bin_mesh(bin);
  impl_->K = intrinsics;
  impl_->gl = std::make_unique<GlRenderer>(intrinsics.width, intrinsics.height, backend);
  require_input(intrinsics.width <= impl_->gl->max_size() && intrinsics.height <= impl_->gl->max_size(),
                "camera.intrinsics: image of " + std::to_string(intrinsics.width) + "x" + std::to_string(intrinsics.height) +
                    " exceeds the renderer's limit of " + std::to_string(impl_->gl->max_size()) + " pixels a side");
  impl_->bin_mesh = impl_->gl->upload(bin_mesh);
  impl_->boxes.push_back(bin_mesh.bounding_box());
}

RangeFinder::~RangeFinder() = default;
RangeFinder::RangeFinder(RangeFinder&&) noexcept = default;
RangeFinder& RangeFinder::operator=(RangeFinder&&) noexcept = default;

int RangeFinder::add_mesh(const TriangleMesh& mesh) {
  require_input(!mesh.empty(), "render: add_mesh: the mesh has no triangles");
  for (const auto& p : mesh.vertices) require_input(p.allFinite(), "render: add_mesh: the mesh has a non-finite vertex");
  const int n = static_cast<int>(mesh.vertices.size());
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
    const Eigen::Vector3i& tri = mesh.triangles[t];
    require_input(tri.minCoeff() >= 0 && tri.maxCoeff() < n,
                  "render: add_mesh: triangle " + std::to_string(t) + " indexes a vertex outside 0.." + std::to_string(n - 1));
  }
  const int id = impl_->gl->upload(mesh);
  impl_->boxes.push_back(mesh.bounding_box());
  return id;
}

int RangeFinder::mesh_count() const { return impl_->gl->mesh_count() - 1; }
const CameraIntrinsics& RangeFinder::intrinsics() const { return impl_->K; }
RenderBackend RangeFinder::backend() const { return impl_->gl->backend(); }
void RangeFinder::set_draw_bin(bool draw) { impl_->draw_bin = draw; }

Frame RangeFinder::render(const std::vector<RenderInstance>& instances, const Pose& X_WC) const {
  Frame f;
  render(instances, X_WC, f);
  return f;
}

void RangeFinder::render(const std::vector<RenderInstance>& instances, const Pose& X_WC, Frame& f) const {
  check_camera_pose(X_WC);
  const auto items = impl_->items(instances, impl_->draw_bin);
  IdPass& pass = impl_->pass;
  impl_->gl->draw_ids(impl_->K, X_WC, items, pass);
  const CameraIntrinsics& K = impl_->K;
  const int W = K.width, H = K.height;
  const std::size_t n = static_cast<std::size_t>(W) * H;
  f.depth.width = f.label.width = W;
  f.depth.height = f.label.height = H;
  f.depth.depth.resize(n);
  f.label.label.resize(n);
  f.normals_C.resize(n);

  // Per item: its rotation and translation in C, and the depth range its bounding box spans, which
  // bounds the plane depth of a triangle seen almost edge-on.
  struct ItemInC {
    Eigen::Matrix3d R_CO;
    Eigen::Vector3d p_CO;
    const Eigen::Vector4d* planes_O;
    std::uint16_t label;
    double z_min, z_max;
  };
  thread_local std::vector<ItemInC> in_C;
  in_C.resize(items.size());
  const Pose X_CW = X_WC.inverse();
  for (std::size_t k = 0; k < items.size(); ++k) {
    const Pose X_CO = X_CW * items[k].X_WO;
    const Aabb& box = impl_->boxes[static_cast<std::size_t>(items[k].mesh)];
    const double z_c = (X_CO * box.center()).z(), r = 0.5 * box.size().norm();
    in_C[k] = {X_CO.linear(),
               X_CO.translation(),
               impl_->gl->planes_O(items[k].mesh).data(),
               static_cast<std::uint16_t>(items[k].label),
               z_c - r,
               z_c + r};
  }

  constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
  const std::uint32_t* first_id = pass.first_id.data();
  const std::size_t n_items = items.size();
  const double inv_fx = 1.0 / K.fx, inv_fy = 1.0 / K.fy;
  std::size_t k = 0;  // the item of the last run: neighbouring runs are mostly the same object
  for (int v = 0; v < H; ++v) {
    const double ry = (v - K.cy) * inv_fy;
    const std::size_t row = static_cast<std::size_t>(v) * W;
    const std::uint32_t* ids = pass.id.data() + row;
    float* depth = f.depth.depth.data() + row;
    std::uint16_t* label = f.label.label.data() + row;
    Eigen::Vector3f* normal = f.normals_C.data() + row;
    // One run of pixels that see the same triangle (or nothing) at a time: its plane in C once.
    for (int u0 = 0; u0 < W;) {
      const std::uint32_t id = ids[u0];
      int u1 = u0 + 1;
      while (u1 < W && ids[u1] == id) ++u1;
      if (id == 0) {
        std::fill(depth + u0, depth + u1, kNaN);
        std::fill(label + u0, label + u1, std::uint16_t{0});
        std::fill(normal + u0, normal + u1, Eigen::Vector3f::Zero());
        u0 = u1;
        continue;
      }
      if (!(id >= first_id[k] && id < first_id[k + 1]))
        k = static_cast<std::size_t>(std::upper_bound(first_id, first_id + n_items + 1, id) - first_id) - 1;
      const ItemInC& it = in_C[k];
      const Eigen::Vector4d& plane = it.planes_O[id - first_id[k]];
      const Eigen::Vector3d n_C = it.R_CO * plane.head<3>();
      const double w_C = plane[3] + n_C.dot(it.p_CO);
      std::fill(label + u0, label + u1, it.label);
      // The ray through pixel u is (rx, ry, 1) with rx = (u - cx)/fx; it meets n·p = w at
      // z = w / (n·ray), and n·ray is affine in u. n·ray >= 0 everywhere on a back face, whose
      // pixels show the camera inside a solid.
      const double a = n_C.y() * ry + n_C.z() - n_C.x() * K.cx * inv_fx, b = n_C.x() * inv_fx;
      const double z_lo = std::max(it.z_min, render_detail::kNear), z_hi = it.z_max;
      if (a + b * u0 < 0.0 && a + b * (u1 - 1) < 0.0) {
        const Eigen::Vector3f n_f = n_C.cast<float>();
        for (int u = u0; u < u1; ++u) depth[u] = static_cast<float>(std::min(std::max(w_C / (a + b * u), z_lo), z_hi));
        std::fill(normal + u0, normal + u1, n_f);
      } else {
        const Eigen::Vector3f n_f = n_C.cast<float>();
        for (int u = u0; u < u1; ++u) {
          const double n_ray = a + b * u;
          const bool front = n_ray < 0.0;
          depth[u] = front ? static_cast<float>(std::min(std::max(w_C / n_ray, z_lo), z_hi)) : kNaN;
          normal[u] = front ? n_f : Eigen::Vector3f::Zero();
        }
      }
      u0 = u1;
    }
  }
}

DepthImage RangeFinder::sense(const Frame& ideal, const std::vector<RenderInstance>& instances, const Pose& X_WC,
                              const SensorParams& params, Rng& rng) const {
  DepthImage out;
  sense(ideal, instances, X_WC, params, rng, out);
  return out;
}

void RangeFinder::sense(const Frame& ideal, const std::vector<RenderInstance>& instances, const Pose& X_WC,
                        const SensorParams& params, Rng& rng, DepthImage& out) const {
  validate_sensor_params(params);
  check_camera_pose(X_WC);
  const CameraIntrinsics& K = impl_->K;
  require_input(ideal.depth.width == K.width && ideal.depth.height == K.height &&
                    ideal.depth.depth.size() == static_cast<std::size_t>(K.width) * K.height &&
                    ideal.normals_C.size() == ideal.depth.depth.size(),
                "render: sense: the ideal frame does not match the camera size " + std::to_string(K.width) + "x" +
                    std::to_string(K.height));
  render_detail::EmitterView& emitter = impl_->emitter;
  bool have_emitter = false;
  if (params.shadow) {
    const auto E = render_detail::emitter_intrinsics_covering(ideal, K, params.emitter_offset_C, impl_->gl->max_size());
    if (E) {
      Pose X_CE = Pose::Identity();
      X_CE.translation() = params.emitter_offset_C;
      const auto items = impl_->items(instances, impl_->draw_bin);
      impl_->gl->draw_depth(*E, X_WC * X_CE, items, render_detail::PixelRect{0, 0, E->width, E->height}, emitter.depth);
      emitter.K = *E;
      have_emitter = true;
    }
  }
  render_detail::apply_sensor_model(ideal, K, params, have_emitter ? &emitter : nullptr, rng, out);
}

std::vector<Visibility> RangeFinder::visibility(const std::vector<RenderInstance>& instances, const Pose& X_WC) const {
  return visibility(render(instances, X_WC), instances, X_WC);
}

std::vector<Visibility> RangeFinder::visibility(const Frame& ideal, const std::vector<RenderInstance>& instances,
                                                const Pose& X_WC) const {
  check_camera_pose(X_WC);
  const auto items = impl_->items(instances, false);
  require_input(ideal.label.width == impl_->K.width && ideal.label.height == impl_->K.height,
                "render: visibility: the frame does not match the camera size");
  std::vector<std::size_t> histogram(65536, 0);
  for (const std::uint16_t l : ideal.label.label) ++histogram[l];
  std::vector<Visibility> out(instances.size());
  const Pose X_CW = X_WC.inverse();
  for (std::size_t i = 0; i < instances.size(); ++i) {
    out[i].label = instances[i].label;
    out[i].visible_pixels = histogram[static_cast<std::size_t>(instances[i].label)];
    const Pose X_CO = X_CW * items[i].X_WO;
    const Impl::AloneKey key = impl_->alone_key(items[i], X_CW);
    auto cached = impl_->alone_pixels.find(key);
    if (cached == impl_->alone_pixels.end()) {
      // Alone, every drawn pixel (window depth below 1) is this instance, whatever its label.
      std::size_t count = 0;
      const auto rect = screen_bounds(impl_->boxes[static_cast<std::size_t>(items[i].mesh)], X_CO, impl_->K);
      if (rect.width > 0 && rect.height > 0) {  // else entirely outside the image
        std::vector<float>& z = impl_->lone_z;
        impl_->gl->draw_depth(impl_->K, X_WC, {items[i]}, rect, z);
        for (const float d : z) count += (d < 1.0f) ? 1 : 0;
        impl_->remember_silhouette(key, rect, z);  // so silhouettes() of this frame need not draw it again
      }
      if (impl_->alone_pixels.size() >= Impl::kMaxAloneEntries) impl_->alone_pixels.clear();
      cached = impl_->alone_pixels.emplace(key, count).first;
    }
    out[i].unoccluded_pixels = cached->second;
    out[i].fraction = out[i].unoccluded_pixels > 0
                          ? static_cast<double>(out[i].visible_pixels) / static_cast<double>(out[i].unoccluded_pixels)
                          : 0.0;
  }
  return out;
}

std::vector<Silhouette> RangeFinder::silhouettes(const std::vector<RenderInstance>& instances, const Pose& X_WC) const {
  check_camera_pose(X_WC);
  const auto items = impl_->items(instances, false);
  const Pose X_CW = X_WC.inverse();
  std::vector<Silhouette> out(instances.size());
  for (std::size_t i = 0; i < instances.size(); ++i) {
    const Impl::AloneKey key = impl_->alone_key(items[i], X_CW);
    auto cached = impl_->alone_masks.find(key);
    if (cached == impl_->alone_masks.end()) {
      const auto rect = screen_bounds(impl_->boxes[static_cast<std::size_t>(items[i].mesh)], X_CW * items[i].X_WO, impl_->K);
      std::vector<float>& z = impl_->lone_z;
      z.clear();
      if (rect.width > 0 && rect.height > 0) impl_->gl->draw_depth(impl_->K, X_WC, {items[i]}, rect, z);  // else outside the image
      cached = impl_->remember_silhouette(key, rect, z);
    }
    out[i] = cached->second;
  }
  return out;
}

}  // namespace binpick
