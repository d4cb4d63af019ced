// OSMesa (llvmpipe) passes. Depth is not read from the z-buffer: the fragment shader writes the
// camera-frame z of the fragment (perspective-correct, float), which is exact to ~1e-7 relative,
// so no near/far linearization error enters. The z-buffer only decides visibility.
#define GL_GLEXT_PROTOTYPES 1
#include "gl_renderer.hpp"

#include <GL/osmesa.h>
#include <GL/gl.h>
#include <GL/glext.h>

#include <spdlog/spdlog.h>

#include <algorithm>
#include <stdexcept>
#include <string>

namespace binpick::render_detail {
namespace {

const char* const kVertexShader = R"(#version 330 core
layout(location = 0) in vec3 position_O;
layout(location = 1) in vec3 normal_O;
uniform mat4 clip_from_object;
uniform mat4 camera_from_object;
out vec3 p_C;
flat out vec3 n_C;
void main() {
  p_C = (camera_from_object * vec4(position_O, 1.0)).xyz;
  n_C = mat3(camera_from_object) * normal_O;
  gl_Position = clip_from_object * vec4(position_O, 1.0);
}
)";

// A fragment seen from behind (dot(n, p) >= 0) means the camera is inside a solid: flagged with z < 0.
const char* const kFragmentShader = R"(#version 330 core
in vec3 p_C;
flat in vec3 n_C;
uniform float label;
layout(location = 0) out vec4 normal_z;
layout(location = 1) out vec4 label_out;
void main() {
  bool front = dot(n_C, p_C) < 0.0;
  normal_z = vec4(n_C, front ? p_C.z : -1.0);
  label_out = vec4(label, 0.0, 0.0, 1.0);
}
)";

// Depth-only passes (emitter, lone objects) write no colour: the z-buffer is the whole output.
const char* const kDepthVertexShader = R"(#version 330 core
layout(location = 0) in vec3 position_O;
uniform mat4 clip_from_object;
void main() { gl_Position = clip_from_object * vec4(position_O, 1.0); }
)";
const char* const kDepthFragmentShader = R"(#version 330 core
void main() {}
)";

GLuint compile(GLenum type, const char* source) {
  const GLuint shader = glCreateShader(type);
  glShaderSource(shader, 1, &source, nullptr);
  glCompileShader(shader);
  GLint ok = GL_FALSE;
  glGetShaderiv(shader, GL_COMPILE_STATUS, &ok);
  if (ok != GL_TRUE) {
    char log[2048] = {0};
    glGetShaderInfoLog(shader, sizeof(log) - 1, nullptr, log);
    throw std::runtime_error(std::string("render: shader compilation failed: ") + log);
  }
  return shader;
}

GLuint link(const char* vertex_source, const char* fragment_source) {
  const GLuint vs = compile(GL_VERTEX_SHADER, vertex_source);
  const GLuint fs = compile(GL_FRAGMENT_SHADER, fragment_source);
  const GLuint program = glCreateProgram();
  glAttachShader(program, vs);
  glAttachShader(program, fs);
  glLinkProgram(program);
  GLint ok = GL_FALSE;
  glGetProgramiv(program, GL_LINK_STATUS, &ok);
  glDeleteShader(vs);
  glDeleteShader(fs);
  if (ok != GL_TRUE) {
    char log[2048] = {0};
    glGetProgramInfoLog(program, sizeof(log) - 1, nullptr, log);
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
  GLsizei vertex_count = 0;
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

void set_culling(bool cull) {
  if (cull)
    glEnable(GL_CULL_FACE);
  else
    glDisable(GL_CULL_FACE);
}

}  // namespace

struct GlRenderer::State {
  OSMesaContext context = nullptr;
  std::vector<unsigned char> default_buffer;
  int default_width = 1;
  int default_height = 1;
  GLuint program = 0;
  GLint u_clip = -1, u_camera = -1, u_label = -1;
  GLuint depth_program = 0;
  GLint u_depth_clip = -1;
  GLuint fbo = 0, color_normal_z = 0, color_label = 0, depth = 0;
  int fbo_width = 0, fbo_height = 0;
  int max_size = 0;
  std::vector<GpuMesh> meshes;

  // Here rather than in ~GlRenderer so a constructor that throws after creating it still frees it.
  ~State() {
    if (context != nullptr) OSMesaDestroyContext(context);
  }

  void make_current() {
    if (OSMesaGetCurrentContext() == context) return;
    if (!OSMesaMakeCurrent(context, default_buffer.data(), GL_UNSIGNED_BYTE, default_width, default_height))
      throw std::runtime_error("render: OSMesaMakeCurrent failed");
  }

  void begin_pass(const CameraIntrinsics& K, const PixelRect& r, bool colour);
  template <typename SetUniforms>
  void draw_items(const CameraIntrinsics& K, const Pose& X_WC, const std::vector<DrawItem>& items, SetUniforms&& set_uniforms);

  void ensure_fbo(int width, int height) {
    if (width <= fbo_width && height <= fbo_height) return;
    const int w = std::max(width, fbo_width), h = std::max(height, fbo_height);
    if (fbo == 0) glGenFramebuffers(1, &fbo);
    if (color_normal_z == 0) glGenRenderbuffers(1, &color_normal_z);
    if (color_label == 0) glGenRenderbuffers(1, &color_label);
    if (depth == 0) glGenRenderbuffers(1, &depth);
    glBindRenderbuffer(GL_RENDERBUFFER, color_normal_z);
    glRenderbufferStorage(GL_RENDERBUFFER, GL_RGBA32F, w, h);
    glBindRenderbuffer(GL_RENDERBUFFER, color_label);
    glRenderbufferStorage(GL_RENDERBUFFER, GL_R32F, w, h);
    glBindRenderbuffer(GL_RENDERBUFFER, depth);
    glRenderbufferStorage(GL_RENDERBUFFER, GL_DEPTH_COMPONENT32F, w, h);
    glBindFramebuffer(GL_FRAMEBUFFER, fbo);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, color_normal_z);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT1, GL_RENDERBUFFER, color_label);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, depth);
    const GLenum buffers[2] = {GL_COLOR_ATTACHMENT0, GL_COLOR_ATTACHMENT1};
    glDrawBuffers(2, buffers);
    const GLenum status = glCheckFramebufferStatus(GL_FRAMEBUFFER);
    if (status != GL_FRAMEBUFFER_COMPLETE)
      throw std::runtime_error("render: framebuffer of " + std::to_string(w) + "x" + std::to_string(h) +
                               " is incomplete (status " + std::to_string(status) + ")");
    fbo_width = w;
    fbo_height = h;
  }
};

GlRenderer::GlRenderer(int width, int height) : s_(std::make_unique<State>()) {
  const int attribs[] = {OSMESA_FORMAT,
                         OSMESA_RGBA,
                         OSMESA_DEPTH_BITS,
                         24,
                         OSMESA_STENCIL_BITS,
                         0,
                         OSMESA_ACCUM_BITS,
                         0,
                         OSMESA_PROFILE,
                         OSMESA_CORE_PROFILE,
                         OSMESA_CONTEXT_MAJOR_VERSION,
                         3,
                         OSMESA_CONTEXT_MINOR_VERSION,
                         3,
                         0};
  s_->context = OSMesaCreateContextAttribs(attribs, nullptr);
  if (s_->context == nullptr)
    throw std::runtime_error("render: OSMesaCreateContextAttribs failed (OpenGL 3.3 core via OSMesa/llvmpipe required)");
  // The default framebuffer is never drawn into (everything goes to the FBO), so keep it tiny.
  (void)width;
  (void)height;
  s_->default_buffer.assign(4 * s_->default_width * s_->default_height, 0);
  s_->make_current();

  s_->program = link(kVertexShader, kFragmentShader);
  s_->u_clip = glGetUniformLocation(s_->program, "clip_from_object");
  s_->u_camera = glGetUniformLocation(s_->program, "camera_from_object");
  s_->u_label = glGetUniformLocation(s_->program, "label");
  s_->depth_program = link(kDepthVertexShader, kDepthFragmentShader);
  s_->u_depth_clip = glGetUniformLocation(s_->depth_program, "clip_from_object");

  GLint max_rb = 0, max_vp[2] = {0, 0};
  glGetIntegerv(GL_MAX_RENDERBUFFER_SIZE, &max_rb);
  glGetIntegerv(GL_MAX_VIEWPORT_DIMS, max_vp);
  s_->max_size = std::min({max_rb, max_vp[0], max_vp[1]});

  glEnable(GL_DEPTH_TEST);
  glDepthFunc(GL_LESS);
  // Back faces must be seen to detect a camera inside a solid: culled per draw only where that
  // cannot happen (may_cull). Front faces wind clockwise in window coordinates, because image
  // rows run down (see projection()).
  glDisable(GL_CULL_FACE);
  glFrontFace(GL_CW);
  glCullFace(GL_BACK);
  glDisable(GL_BLEND);
  if (const GLenum err = glGetError(); err != GL_NO_ERROR)
    throw std::runtime_error("render: OpenGL error " + std::to_string(err) + " during setup");
  spdlog::debug("render: OSMesa {} / {}", reinterpret_cast<const char*>(glGetString(GL_VERSION)),
                reinterpret_cast<const char*>(glGetString(GL_RENDERER)));
}

GlRenderer::~GlRenderer() {
  if (s_ == nullptr || s_->context == nullptr) return;
  try {
    s_->make_current();
    for (auto& m : s_->meshes) {
      glDeleteBuffers(1, &m.vbo);
      glDeleteVertexArrays(1, &m.vao);
    }
    if (s_->fbo != 0) glDeleteFramebuffers(1, &s_->fbo);
    const GLuint rbs[3] = {s_->color_normal_z, s_->color_label, s_->depth};
    glDeleteRenderbuffers(3, rbs);
    glDeleteProgram(s_->program);
    glDeleteProgram(s_->depth_program);
  } catch (const std::exception& e) {
    spdlog::warn("render: cleanup failed: {}", e.what());
  }
}

int GlRenderer::max_size() const { return s_->max_size; }
int GlRenderer::mesh_count() const { return static_cast<int>(s_->meshes.size()); }

int GlRenderer::upload(const TriangleMesh& mesh) {
  s_->make_current();
  // Flat shading: each triangle gets its own three vertices carrying the face normal.
  std::vector<float> data;
  data.reserve(mesh.triangles.size() * 18);
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
    const Eigen::Vector3d n = mesh.face_normal(t);
    if (n.squaredNorm() == 0.0) continue;  // degenerate: covers no pixel anyway
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3d& p = mesh.vertices[static_cast<std::size_t>(mesh.triangles[t][k])];
      for (int i = 0; i < 3; ++i) data.push_back(static_cast<float>(p[i]));
      for (int i = 0; i < 3; ++i) data.push_back(static_cast<float>(n[i]));
    }
  }
  GpuMesh g;
  g.vertex_count = static_cast<GLsizei>(data.size() / 6);
  g.closed = mesh.is_watertight() && mesh.volume() > 0.0;
  g.box_O = mesh.bounding_box();
  glGenVertexArrays(1, &g.vao);
  glBindVertexArray(g.vao);
  glGenBuffers(1, &g.vbo);
  glBindBuffer(GL_ARRAY_BUFFER, g.vbo);
  glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(data.size() * sizeof(float)), data.data(), GL_STATIC_DRAW);
  glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, 6 * sizeof(float), nullptr);
  glEnableVertexAttribArray(0);
  glVertexAttribPointer(1, 3, GL_FLOAT, GL_FALSE, 6 * sizeof(float), reinterpret_cast<void*>(3 * sizeof(float)));
  glEnableVertexAttribArray(1);
  glBindVertexArray(0);
  if (const GLenum err = glGetError(); err != GL_NO_ERROR)
    throw std::runtime_error("render: OpenGL error " + std::to_string(err) + " while uploading a mesh");
  s_->meshes.push_back(g);
  return static_cast<int>(s_->meshes.size()) - 1;
}

// Binds the framebuffer for K, keeps clears and fragments inside `r`, clears depth and selects the
// attachments written; the caller draws with its program and reads back what it needs.
void GlRenderer::State::begin_pass(const CameraIntrinsics& K, const PixelRect& r, bool colour) {
  make_current();
  ensure_fbo(K.width, K.height);
  glBindFramebuffer(GL_FRAMEBUFFER, fbo);
  glViewport(0, 0, K.width, K.height);
  glEnable(GL_SCISSOR_TEST);
  glScissor(r.x, r.y, r.width, r.height);
  const GLenum buffers[2] = {static_cast<GLenum>(colour ? GL_COLOR_ATTACHMENT0 : GL_NONE),
                             static_cast<GLenum>(colour ? GL_COLOR_ATTACHMENT1 : GL_NONE)};
  glDrawBuffers(2, buffers);
  if (colour) {
    const GLfloat zero[4] = {0.0f, 0.0f, 0.0f, 0.0f};
    glClearBufferfv(GL_COLOR, 0, zero);
    glClearBufferfv(GL_COLOR, 1, zero);
  }
  glClearDepth(1.0);
  glClear(GL_DEPTH_BUFFER_BIT);
}

// Draws every item with back faces culled where may_cull allows; `set_uniforms(g, X_CO)` sets the
// bound program's per-item uniforms.
template <typename SetUniforms>
void GlRenderer::State::draw_items(const CameraIntrinsics& K, const Pose& X_WC, const std::vector<DrawItem>& items,
                                   SetUniforms&& set_uniforms) {
  const Pose X_CW = X_WC.inverse();
  for (const DrawItem& item : items) {
    const GpuMesh& g = meshes.at(static_cast<std::size_t>(item.mesh));
    const Pose X_CO = X_CW * item.X_WO;  // composed in double, converted once by set_uniforms
    set_culling(may_cull(g, K, X_CO));
    set_uniforms(item, X_CO);
    glBindVertexArray(g.vao);
    glDrawArrays(GL_TRIANGLES, 0, g.vertex_count);
  }
  glBindVertexArray(0);
  glDisable(GL_CULL_FACE);
}

namespace {
void end_pass(const char* what) {
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
  if (const GLenum err = glGetError(); err != GL_NO_ERROR)
    throw std::runtime_error("render: OpenGL error " + std::to_string(err) + " while " + what);
}
}  // namespace

void GlRenderer::draw(const CameraIntrinsics& K, const Pose& X_WC, const std::vector<DrawItem>& items, RawPass& out) {
  const PixelRect r{0, 0, K.width, K.height};
  s_->begin_pass(K, r, true);
  glUseProgram(s_->program);
  const Eigen::Matrix4d P = projection(K);
  s_->draw_items(K, X_WC, items, [&](const DrawItem& item, const Pose& X_CO) {
    const Eigen::Matrix4f clip = (P * X_CO.matrix()).cast<float>();
    const Eigen::Matrix4f camera = X_CO.matrix().cast<float>();
    glUniformMatrix4fv(s_->u_clip, 1, GL_FALSE, clip.data());  // Eigen is column-major like GL
    glUniformMatrix4fv(s_->u_camera, 1, GL_FALSE, camera.data());
    glUniform1f(s_->u_label, item.label);
  });
  out.width = r.width;
  out.height = r.height;
  const std::size_t n = static_cast<std::size_t>(r.width) * static_cast<std::size_t>(r.height);
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  out.normal_z.resize(4 * n);
  glReadBuffer(GL_COLOR_ATTACHMENT0);
  glReadPixels(r.x, r.y, r.width, r.height, GL_RGBA, GL_FLOAT, out.normal_z.data());
  out.label.resize(n);
  glReadBuffer(GL_COLOR_ATTACHMENT1);
  glReadPixels(r.x, r.y, r.width, r.height, GL_RED, GL_FLOAT, out.label.data());
  end_pass("rendering");
}

void GlRenderer::draw_depth(const CameraIntrinsics& K, const Pose& X_WC, const std::vector<DrawItem>& items, const PixelRect& r,
                            std::vector<float>& z) {
  s_->begin_pass(K, r, false);
  glUseProgram(s_->depth_program);
  const Eigen::Matrix4d P = projection(K);
  s_->draw_items(K, X_WC, items, [&](const DrawItem&, const Pose& X_CO) {
    const Eigen::Matrix4f clip = (P * X_CO.matrix()).cast<float>();
    glUniformMatrix4fv(s_->u_depth_clip, 1, GL_FALSE, clip.data());
  });
  const std::size_t n = static_cast<std::size_t>(r.width) * static_cast<std::size_t>(r.height);
  z.resize(n);
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  glReadPixels(r.x, r.y, r.width, r.height, GL_DEPTH_COMPONENT, GL_FLOAT, z.data());
  // Window depth d in [0, 1] back to camera z: z_ndc = 2d - 1 = (f + n)/(f - n) - 2fn / ((f - n) z).
  // With a 32-bit float depth buffer the error is ~z²·6e-8/n: 6 µm at 1 m.
  const double f = kFar, nr = kNear;
  for (float& d : z) {
    const double z_ndc = 2.0 * d - 1.0;
    d = d < 1.0f ? static_cast<float>(2.0 * f * nr / ((f + nr) - z_ndc * (f - nr))) : 0.0f;
  }
  end_pass("rendering depth");
}

}  // namespace binpick::render_detail
