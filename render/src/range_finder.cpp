// RangeFinder: input checks, the bin mesh, and the conversion of raw GL passes into Frames.
#include "binpick/render/range_finder.hpp"

#include "binpick/core/error.hpp"
#include "binpick/core/hash.hpp"
#include "gl_renderer.hpp"
#include "sensor_model.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <string>
#include <unordered_map>

namespace binpick {

using render_detail::DrawItem;
using render_detail::GlRenderer;
using render_detail::RawPass;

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
  mutable RawPass pass;                        // reused buffers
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

  std::vector<DrawItem> items(const std::vector<RenderInstance>& instances, bool with_bin) const {
    std::vector<DrawItem> out;
    out.reserve(instances.size() + 1);
    if (with_bin) out.push_back({bin_mesh, 0.0f, Pose::Identity()});
    for (std::size_t i = 0; i < instances.size(); ++i) {
      const RenderInstance& r = instances[i];
      const std::string where = "render: instance " + std::to_string(i);
      require_input(r.mesh >= 0 && r.mesh < gl->mesh_count() && r.mesh != bin_mesh,
                    where + ": mesh index " + std::to_string(r.mesh) + " was not returned by add_mesh");
      require_input(r.label >= 0 && r.label <= 65535, where + ": label must be in 0..65535, got " + std::to_string(r.label));
      require_input(is_valid_pose(r.X_WO), where + ": pose X_WO is not a finite rigid transform: " + to_string(r.X_WO));
      out.push_back({r.mesh, static_cast<float>(r.label), r.X_WO});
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

RangeFinder::RangeFinder(const CameraIntrinsics& intrinsics, const BinParams& bin) : impl_(std::make_unique<Impl>()) {
  intrinsics.validate("camera.intrinsics");
  // Beyond this the per-frame buffers (~40 bytes a pixel) stop being a camera and become a bug.
  require_input(static_cast<long long>(intrinsics.width) * intrinsics.height <= 8192LL * 8192LL,
                "camera.intrinsics: image of " + std::to_string(intrinsics.width) + "x" + std::to_string(intrinsics.height) +
                    " exceeds 64 Mpixel");
  const TriangleMesh bin_mesh = make_bin_mesh(bin);
  impl_->K = intrinsics;
  impl_->gl = std::make_unique<GlRenderer>(intrinsics.width, intrinsics.height);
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
void RangeFinder::set_draw_bin(bool draw) { impl_->draw_bin = draw; }

Frame RangeFinder::render(const std::vector<RenderInstance>& instances, const Pose& X_WC) const {
  Frame f;
  render(instances, X_WC, f);
  return f;
}

void RangeFinder::render(const std::vector<RenderInstance>& instances, const Pose& X_WC, Frame& f) const {
  check_camera_pose(X_WC);
  const auto items = impl_->items(instances, impl_->draw_bin);
  RawPass& pass = impl_->pass;
  impl_->gl->draw(impl_->K, X_WC, items, pass);
  const int W = impl_->K.width, H = impl_->K.height;
  const std::size_t n = static_cast<std::size_t>(W) * H;
  f.depth.width = f.label.width = W;
  f.depth.height = f.label.height = H;
  f.depth.depth.resize(n);
  f.label.label.resize(n);
  f.normals_C.resize(n);
  constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
  for (std::size_t i = 0; i < n; ++i) {
    const float* q = &pass.normal_z[4 * i];
    const float z = q[3];
    f.label.label[i] = static_cast<std::uint16_t>(pass.label[i] + 0.5f);  // exact small integers
    if (z > 0.0f) {
      f.depth.depth[i] = z;
      f.normals_C[i] = Eigen::Vector3f(q[0], q[1], q[2]);
    } else {
      f.depth.depth[i] = kNaN;
      f.normals_C[i].setZero();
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
      impl_->gl->draw_depth(*E, X_WC * X_CE, items, render_detail::PixelRect{0, 0, E->width, E->height}, emitter.z);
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
    Impl::AloneKey key;
    key.mesh = items[i].mesh;
    Eigen::Map<Eigen::Matrix3d>(key.X_CO) = X_CO.linear();
    Eigen::Map<Eigen::Vector3d>(key.X_CO + 9) = X_CO.translation();
    auto cached = impl_->alone_pixels.find(key);
    if (cached == impl_->alone_pixels.end()) {
      // Alone, every drawn pixel (z != 0) is this instance, whatever its label.
      std::size_t count = 0;
      const auto rect = screen_bounds(impl_->boxes[static_cast<std::size_t>(items[i].mesh)], X_CO, impl_->K);
      if (rect.width > 0 && rect.height > 0) {  // else entirely outside the image
        std::vector<float>& z = impl_->lone_z;
        impl_->gl->draw_depth(impl_->K, X_WC, {items[i]}, rect, z);
        for (const float zi : z) count += (zi != 0.0f) ? 1 : 0;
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

}  // namespace binpick
