// The GL passes. The camera pass writes one 32-bit triangle id per pixel and nothing else: depth
// and normal are then computed on the CPU from that triangle's plane (exact ray-plane
// intersection in double), so llvmpipe interpolates no attribute, clears and reads back one
// channel, and each vertex is shaded once (indexed meshes with shared vertices).
#include "gl_renderer.hpp"

#include "gl_context.hpp"

#include <algorithm>
#include <cstdlib>
#include <limits>
#include <stdexcept>
#include <string>

namespace binpick::render_detail {
namespace {

const char* const kVertexShader = R"(#version 330 core
layout(location = 0) in vec3 position_O;
uniform mat4 clip_from_object;
void main() { gl_Position = clip_from_object * vec4(position_O, 1.0); }
)";

// gl_PrimitiveID counts the triangles of the draw call in index-buffer order, culled ones included.
const char* const kIdFragmentShader = R"(#version 330 core
uniform uint first_id;
layout(location = 0) out uint id;
void main() { id = first_id + uint(gl_PrimitiveID); }
)";

// Depth-only passes (emitter, lone objects) write no colour: the z-buffer is the whole output.
const char* const kDepthFragmentShader = R"(#version 330 core
void main() {}
)";

GLuint compile(const GlApi& gl, GLenum type, const char* source) {
  const GLuint shader = gl.CreateShader(type);
  gl.ShaderSource(shader, 1, &source, nullptr);
  gl.CompileShader(shader);
  GLint ok = GL_FALSE;
  gl.GetShaderiv(shader, GL_COMPILE_STATUS, &ok);
  if (ok != GL_TRUE) {
    char log[2048] = {0};
    gl.GetShaderInfoLog(shader, sizeof(log) - 1, nullptr, log);
    throw std::runtime_error(std::string("render: shader compilation failed: ") + log);
  }
  return shader;
}

GLuint link(const GlApi& gl, const char* vertex_source, const char* fragment_source) {
  const GLuint vs = compile(gl, GL_VERTEX_SHADER, vertex_source);
  const GLuint fs = compile(gl, GL_FRAGMENT_SHADER, fragment_source);
  const GLuint program = gl.CreateProgram();
  gl.AttachShader(program, vs);
  gl.AttachShader(program, fs);
  gl.LinkProgram(program);
  GLint ok = GL_FALSE;
  gl.GetProgramiv(program, GL_LINK_STATUS, &ok);
  gl.DeleteShader(vs);
  gl.DeleteShader(fs);
  if (ok != GL_TRUE) {
    char log[2048] = {0};
    gl.GetProgramInfoLog(program, sizeof(log) - 1, nullptr, log);
    throw std::runtime_error(std::string("render: shader link failed: ") + log);
  }
  return program;
}

// OpenCV intrinsics -> clip space. Window x = u + 0.5 (GL pixel centres at half integers) and
// window y = v + 0.5, so GL row v is image row v (no flip; the handedness flip is harmless
// because front/back is decided from the normal, not the winding).
Eigen::Matrix4d projection(const CameraIntrinsics& K) {
  const double w = K.width, h = K.height, n = kNear, f = kFar;
  Eigen::Matrix4d P = Eigen::Matrix4d::Zero();
  P(0, 0) = 2.0 * K.fx / w;
  P(0, 2) = 2.0 * (K.cx + 0.5) / w - 1.0;
  P(1, 1) = 2.0 * K.fy / h;
  P(1, 2) = 2.0 * (K.cy + 0.5) / h - 1.0;
  P(2, 2) = (f + n) / (f - n);
  P(2, 3) = -2.0 * f * n / (f - n);
  P(3, 2) = 1.0;
  return P;
}

struct GpuMesh {
  GLuint vao = 0;
  GLuint vbo = 0;
  GLuint ebo = 0;
  GLsizei index_count = 0;
  std::vector<Eigen::Vector4d> planes_O;
  // A closed, outward mesh seen from outside shows only front faces first along every ray, so its
  // back faces can be culled without changing a pixel (about half the raster work). Near or inside
  // the box the near plane may cut it open (or the camera is inside a solid, which must show).
  bool closed = false;
  Aabb box_O;
};

// Whether X_WC's centre is clear of the mesh box by more than the near plane can cut into it: the
// frustum nearer than kNear reaches kNear·|(x/z, y/z, 1)| from the centre, below 2·kNear·(1 + tan)
// for any sane field of view.
bool may_cull(const GpuMesh& g, const CameraIntrinsics& K, const Pose& X_CO) {
  if (!g.closed || g.box_O.empty()) return false;
  const double tan_max = std::max({K.cx + 1.0, K.width - K.cx, 1.0}) / K.fx + std::max({K.cy + 1.0, K.height - K.cy, 1.0}) / K.fy;
  const double margin = 2.0 * kNear * (1.0 + tan_max);
  const Eigen::Vector3d c_O = X_CO.inverse().translation();  // the camera centre in the object frame
  return ((c_O.array() < g.box_O.min.array() - margin) || (c_O.array() > g.box_O.max.array() + margin)).any();
}

}  // namespace

struct GlRenderer::State {
  explicit State(RenderBackend backend) : context(backend), gl(context.gl()) {}
  GlContext context;
  const GlApi& gl;
  GLuint id_program = 0;
  GLint u_id_clip = -1, u_first_id = -1;
  GLuint depth_program = 0;
  GLint u_depth_clip = -1;
  GLuint fbo = 0, color_id = 0, depth = 0;
  int fbo_width = 0, fbo_height = 0;
  int max_size = 0;
  bool culling = false;
  std::vector<GpuMesh> meshes;

  void begin_pass(const CameraIntrinsics& K, const PixelRect& r, bool ids);
  template <typename SetUniforms>
  void draw_items(const CameraIntrinsics& K, const Pose& X_WC, const std::vector<DrawItem>& items, SetUniforms&& set_uniforms);
  void end_pass(const char* what) const {
    if (const GLenum err = gl.GetError(); err != GL_NO_ERROR)
      throw std::runtime_error("render: OpenGL error " + std::to_string(err) + " while " + what);
  }

  void set_culling(bool cull) {
    if (cull == culling) return;
    if (cull)
      gl.Enable(GL_CULL_FACE);
    else
      gl.Disable(GL_CULL_FACE);
    culling = cull;
  }

  void ensure_fbo(int width, int height) {
    if (width <= fbo_width && height <= fbo_height) return;
    const int w = std::max(width, fbo_width), h = std::max(height, fbo_height);
    if (fbo == 0) gl.GenFramebuffers(1, &fbo);
    if (color_id == 0) gl.GenRenderbuffers(1, &color_id);
    if (depth == 0) gl.GenRenderbuffers(1, &depth);
    gl.BindRenderbuffer(GL_RENDERBUFFER, color_id);
    gl.RenderbufferStorage(GL_RENDERBUFFER, GL_R32UI, w, h);
    gl.BindRenderbuffer(GL_RENDERBUFFER, depth);
    gl.RenderbufferStorage(GL_RENDERBUFFER, GL_DEPTH_COMPONENT32F, w, h);
    gl.BindFramebuffer(GL_FRAMEBUFFER, fbo);
    gl.FramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, color_id);
    gl.FramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, depth);
    const GLenum buffer = GL_COLOR_ATTACHMENT0;
    gl.DrawBuffers(1, &buffer);
    const GLenum status = gl.CheckFramebufferStatus(GL_FRAMEBUFFER);
    if (status != GL_FRAMEBUFFER_COMPLETE)
      throw std::runtime_error("render: framebuffer of " + std::to_string(w) + "x" + std::to_string(h) +
                               " is incomplete (status " + std::to_string(status) + ")");
    fbo_width = w;
    fbo_height = h;
  }
};

GlRenderer::GlRenderer(int width, int height, RenderBackend backend) : s_(std::make_unique<State>(backend)) {
  // The framebuffer grows on demand (the emitter pass may need a larger one than the camera).
  (void)width;
  (void)height;
  const GlApi& gl = s_->gl;
  s_->id_program = link(gl, kVertexShader, kIdFragmentShader);
  s_->u_id_clip = gl.GetUniformLocation(s_->id_program, "clip_from_object");
  s_->u_first_id = gl.GetUniformLocation(s_->id_program, "first_id");
  s_->depth_program = link(gl, kVertexShader, kDepthFragmentShader);
  s_->u_depth_clip = gl.GetUniformLocation(s_->depth_program, "clip_from_object");

  GLint max_rb = 0, max_vp[2] = {0, 0};
  gl.GetIntegerv(GL_MAX_RENDERBUFFER_SIZE, &max_rb);
  gl.GetIntegerv(GL_MAX_VIEWPORT_DIMS, max_vp);
  s_->max_size = std::min({max_rb, max_vp[0], max_vp[1]});

  gl.Enable(GL_DEPTH_TEST);
  gl.DepthFunc(GL_LESS);
  // Back faces must be seen to detect a camera inside a solid: culled per draw only where that
  // cannot happen (may_cull). Front faces wind clockwise in window coordinates, because image
  // rows run down (see projection()).
  gl.Disable(GL_CULL_FACE);
  gl.FrontFace(GL_CW);
  gl.CullFace(GL_BACK);
  gl.Disable(GL_BLEND);
  gl.PixelStorei(GL_PACK_ALIGNMENT, 1);
  if (const GLenum err = gl.GetError(); err != GL_NO_ERROR)
    throw std::runtime_error("render: OpenGL error " + std::to_string(err) + " during setup");
}

GlRenderer::~GlRenderer() {
  if (s_ == nullptr) return;
  try {
    s_->context.make_current();
    const GlApi& gl = s_->gl;
    for (auto& m : s_->meshes) {
      const GLuint buffers[2] = {m.vbo, m.ebo};
      gl.DeleteBuffers(2, buffers);
      gl.DeleteVertexArrays(1, &m.vao);
    }
    if (s_->fbo != 0) gl.DeleteFramebuffers(1, &s_->fbo);
    const GLuint rbs[2] = {s_->color_id, s_->depth};
    gl.DeleteRenderbuffers(2, rbs);
    gl.DeleteProgram(s_->id_program);
    gl.DeleteProgram(s_->depth_program);
  } catch (const std::exception&) {
    // The context goes with it; nothing else to free.
  }
}

int GlRenderer::max_size() const { return s_->max_size; }
int GlRenderer::mesh_count() const { return static_cast<int>(s_->meshes.size()); }
RenderBackend GlRenderer::backend() const { return s_->context.backend(); }
const std::vector<Eigen::Vector4d>& GlRenderer::planes_O(int mesh) const {
  return s_->meshes.at(static_cast<std::size_t>(mesh)).planes_O;
}

int GlRenderer::upload(const TriangleMesh& mesh) {
  s_->context.make_current();
  const GlApi& gl = s_->gl;
  std::vector<float> positions;
  positions.reserve(3 * mesh.vertices.size());
  for (const auto& p : mesh.vertices)
    for (int i = 0; i < 3; ++i) positions.push_back(static_cast<float>(p[i]));
  GpuMesh g;
  std::vector<GLuint> indices;
  indices.reserve(3 * mesh.triangles.size());
  g.planes_O.reserve(mesh.triangles.size());
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
    const Eigen::Vector3d n = mesh.face_normal(t);
    if (n.squaredNorm() == 0.0) continue;  // degenerate: covers no pixel anyway
    const Eigen::Vector3i& tri = mesh.triangles[t];
    for (int k = 0; k < 3; ++k) indices.push_back(static_cast<GLuint>(tri[k]));
    g.planes_O.emplace_back(n.x(), n.y(), n.z(), n.dot(mesh.vertices[static_cast<std::size_t>(tri[0])]));
  }
  g.index_count = static_cast<GLsizei>(indices.size());
  g.closed = mesh.is_watertight() && mesh.volume() > 0.0;
  g.box_O = mesh.bounding_box();
  gl.GenVertexArrays(1, &g.vao);
  gl.BindVertexArray(g.vao);
  gl.GenBuffers(1, &g.vbo);
  gl.BindBuffer(GL_ARRAY_BUFFER, g.vbo);
  gl.BufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(positions.size() * sizeof(float)), positions.data(), GL_STATIC_DRAW);
  gl.VertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, 3 * sizeof(float), nullptr);
  gl.EnableVertexAttribArray(0);
  gl.GenBuffers(1, &g.ebo);
  gl.BindBuffer(GL_ELEMENT_ARRAY_BUFFER, g.ebo);  // recorded in the VAO
  gl.BufferData(GL_ELEMENT_ARRAY_BUFFER, static_cast<GLsizeiptr>(indices.size() * sizeof(GLuint)), indices.data(),
                GL_STATIC_DRAW);
  gl.BindVertexArray(0);
  if (const GLenum err = gl.GetError(); err != GL_NO_ERROR)
    throw std::runtime_error("render: OpenGL error " + std::to_string(err) + " while uploading a mesh");
  s_->meshes.push_back(std::move(g));
  return static_cast<int>(s_->meshes.size()) - 1;
}

// Binds the framebuffer for K, keeps clears and fragments inside `r`, clears what the pass writes;
// the caller draws with its program and reads back what it needs.
void GlRenderer::State::begin_pass(const CameraIntrinsics& K, const PixelRect& r, bool ids) {
  context.make_current();
  ensure_fbo(K.width, K.height);
  gl.BindFramebuffer(GL_FRAMEBUFFER, fbo);
  gl.Viewport(0, 0, K.width, K.height);
  gl.Enable(GL_SCISSOR_TEST);
  gl.Scissor(r.x, r.y, r.width, r.height);
  const GLenum buffer = ids ? GL_COLOR_ATTACHMENT0 : GL_NONE;
  gl.DrawBuffers(1, &buffer);
  if (ids) {
    const GLuint zero[4] = {0, 0, 0, 0};
    gl.ClearBufferuiv(GL_COLOR, 0, zero);
  }
  gl.ClearDepth(1.0);
  gl.Clear(GL_DEPTH_BUFFER_BIT);
}

// Draws every item with back faces culled where may_cull allows; `set_uniforms(k, X_CO)` sets the
// bound program's uniforms for item k.
template <typename SetUniforms>
void GlRenderer::State::draw_items(const CameraIntrinsics& K, const Pose& X_WC, const std::vector<DrawItem>& items,
                                   SetUniforms&& set_uniforms) {
  const Pose X_CW = X_WC.inverse();
  static const int exp = getenv("BINPICK_EXP") ? atoi(getenv("BINPICK_EXP")) : 0;
  if (exp == 3) gl.Enable(GL_RASTERIZER_DISCARD);
  for (std::size_t k = 0; k < items.size(); ++k) {
    if (exp == 1 && k > 0) continue;
    const GpuMesh& g = meshes.at(static_cast<std::size_t>(items[k].mesh));
    const Pose X_CO = X_CW * items[k].X_WO;  // composed in double, converted once by set_uniforms
    set_culling(exp == 2 || may_cull(g, K, X_CO));
    if (exp == 2) gl.CullFace(GL_FRONT_AND_BACK);
    set_uniforms(k, X_CO);
    gl.BindVertexArray(g.vao);
    gl.DrawElements(GL_TRIANGLES, g.index_count, GL_UNSIGNED_INT, nullptr);
  }
  gl.BindVertexArray(0);
  if (exp == 3) gl.Disable(GL_RASTERIZER_DISCARD);
  if (exp == 2) gl.CullFace(GL_BACK);
}

void GlRenderer::draw_ids(const CameraIntrinsics& K, const Pose& X_WC, const std::vector<DrawItem>& items, IdPass& out) {
  // Ids are numbered before anything is drawn, so that an overflow throws before GL is touched.
  out.first_id.resize(items.size() + 1);
  std::uint64_t next = 1;  // 0 = nothing drawn
  for (std::size_t k = 0; k < items.size(); ++k) {
    out.first_id[k] = static_cast<std::uint32_t>(next);
    next += s_->meshes.at(static_cast<std::size_t>(items[k].mesh)).planes_O.size();
    if (next > std::numeric_limits<std::uint32_t>::max())
      throw std::runtime_error("render: more than 2^32 - 2 triangles in one frame");
  }
  out.first_id[items.size()] = static_cast<std::uint32_t>(next);

  const PixelRect r{0, 0, K.width, K.height};
  s_->begin_pass(K, r, true);
  const GlApi& gl = s_->gl;
  gl.UseProgram(s_->id_program);
  const Eigen::Matrix4d P = projection(K);
  s_->draw_items(K, X_WC, items, [&](std::size_t k, const Pose& X_CO) {
    const Eigen::Matrix4f clip = (P * X_CO.matrix()).cast<float>();
    gl.UniformMatrix4fv(s_->u_id_clip, 1, GL_FALSE, clip.data());  // Eigen is column-major like GL
    gl.Uniform1ui(s_->u_first_id, out.first_id[k]);
  });
  out.width = r.width;
  out.height = r.height;
  out.id.resize(static_cast<std::size_t>(r.width) * static_cast<std::size_t>(r.height));
  gl.ReadBuffer(GL_COLOR_ATTACHMENT0);
  gl.ReadPixels(r.x, r.y, r.width, r.height, GL_RED_INTEGER, GL_UNSIGNED_INT, out.id.data());
  s_->end_pass("rendering");
}

void GlRenderer::draw_depth(const CameraIntrinsics& K, const Pose& X_WC, const std::vector<DrawItem>& items, const PixelRect& r,
                            std::vector<float>& depth) {
  std::vector<float>& z = depth;
  s_->begin_pass(K, r, false);
  const GlApi& gl = s_->gl;
  gl.UseProgram(s_->depth_program);
  const Eigen::Matrix4d P = projection(K);
  s_->draw_items(K, X_WC, items, [&](std::size_t, const Pose& X_CO) {
    const Eigen::Matrix4f clip = (P * X_CO.matrix()).cast<float>();
    gl.UniformMatrix4fv(s_->u_depth_clip, 1, GL_FALSE, clip.data());
  });
  z.resize(static_cast<std::size_t>(r.width) * static_cast<std::size_t>(r.height));
  gl.ReadPixels(r.x, r.y, r.width, r.height, GL_DEPTH_COMPONENT, GL_FLOAT, z.data());
  s_->end_pass("rendering depth");
}

}  // namespace binpick::render_detail
