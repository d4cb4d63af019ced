// Private to render/: an offscreen OpenGL 3.3 core context from one of the back ends (OSMesa, or
// EGL on Mesa's surfaceless platform) and its entry points. Everything drawn goes to FBOs, so the
// back ends differ only in how the context is created and bound.
#pragma once

#include "binpick/render/range_finder.hpp"
#include "gl_api.hpp"

#include <memory>

namespace binpick::render_detail {

/// Whether libEGL offers Mesa's surfaceless platform (EGL_MESA_platform_surfaceless), which the EGL
/// back end needs at run time (Debian: libegl-mesa0); a cheap query, no display is opened.
bool egl_surfaceless_platform_present();

class GlContext {
 public:
  /// @throws std::runtime_error when the back end cannot create a GL 3.3 core context.
  explicit GlContext(RenderBackend backend);
  ~GlContext();
  GlContext(const GlContext&) = delete;
  GlContext& operator=(const GlContext&) = delete;

  /// Binds this context to the calling thread (cheap when it already is). Another context bound
  /// to the thread, of either back end, is released first.
  void make_current();
  [[nodiscard]] const GlApi& gl() const { return gl_; }
  [[nodiscard]] RenderBackend backend() const { return backend_; }

 private:
  struct Native;
  void release();
  RenderBackend backend_;
  std::unique_ptr<Native> native_;
  GlApi gl_;
};

}  // namespace binpick::render_detail
