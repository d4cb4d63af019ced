// The two context back ends. Both give Mesa's llvmpipe here; the GL entry points come from each
// back end's GetProcAddress (see gl_api.hpp), and a thread-local pointer remembers which context
// is bound so that switching between RangeFinders, of either back end, rebinds only when needed.
#include "gl_context.hpp"

#include <EGL/egl.h>
#include <EGL/eglext.h>
#if BINPICK_HAVE_OSMESA
#include <GL/osmesa.h>
#endif

#include <spdlog/spdlog.h>

#include <cstdio>
#include <cstring>
#include <stdexcept>
#include <string>

namespace binpick::render_detail {

void GlApi::load(GetProcAddress get, const char* backend) {
#define BINPICK_GL_LOAD(ret, name, params)                           \
  name = reinterpret_cast<ret(GLAPIENTRY*) params>(get("gl" #name)); \
  if (name == nullptr)                                               \
    throw std::runtime_error(std::string("render: the ") + backend + " back end has no gl" #name " (OpenGL 3.3 required)");
  BINPICK_GL_FUNCTIONS(BINPICK_GL_LOAD)
#undef BINPICK_GL_LOAD
}

namespace {

thread_local GlContext* t_bound = nullptr;

std::string egl_error(const char* what) {
  char code[16];
  std::snprintf(code, sizeof(code), "0x%04X", static_cast<unsigned>(eglGetError()));
  return std::string("render: EGL back end: ") + what + " failed (EGL error " + code + ")";
}

#if BINPICK_HAVE_OSMESA
GlApi::Proc osmesa_proc(const char* name) { return reinterpret_cast<GlApi::Proc>(OSMesaGetProcAddress(name)); }
#endif
GlApi::Proc egl_proc(const char* name) { return reinterpret_cast<GlApi::Proc>(eglGetProcAddress(name)); }

}  // namespace

bool egl_surfaceless_platform_present() {
  const char* client = eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
  return client != nullptr && std::strstr(client, "EGL_MESA_platform_surfaceless") != nullptr &&
         eglGetProcAddress("eglGetPlatformDisplayEXT") != nullptr;
}

struct GlContext::Native {
#if BINPICK_HAVE_OSMESA
  // OSMesa needs a colour buffer to bind; nothing is drawn into it (everything goes to FBOs).
  OSMesaContext osmesa = nullptr;
  unsigned char osmesa_buffer[4] = {0, 0, 0, 0};
#endif
  EGLDisplay display = EGL_NO_DISPLAY;
  EGLContext egl = EGL_NO_CONTEXT;

  ~Native() {
#if BINPICK_HAVE_OSMESA
    if (osmesa != nullptr) OSMesaDestroyContext(osmesa);
#endif
    if (egl != EGL_NO_CONTEXT) eglDestroyContext(display, egl);
    // The display is not terminated: EGL displays are per process and shared by every context on it.
  }
};

GlContext::GlContext(RenderBackend backend) : backend_(backend), native_(std::make_unique<Native>()) {
  if (!render_backend_available(backend))
    throw std::runtime_error(std::string("render: this build has no ") + to_string(backend) + " back end");
  if (backend == RenderBackend::kOsMesa) {
#if BINPICK_HAVE_OSMESA
    const int attribs[] = {OSMESA_FORMAT,
                           OSMESA_RGBA,
                           OSMESA_DEPTH_BITS,
                           0,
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
    native_->osmesa = OSMesaCreateContextAttribs(attribs, nullptr);
    if (native_->osmesa == nullptr)
      throw std::runtime_error("render: OSMesaCreateContextAttribs failed (OpenGL 3.3 core via OSMesa/llvmpipe required)");
#endif
  } else {
    if (!egl_surfaceless_platform_present())
      throw std::runtime_error(
          "render: EGL back end: libEGL has no EGL_MESA_platform_surfaceless (Mesa's libegl-mesa0 required)");
    auto get_platform_display = reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(eglGetProcAddress("eglGetPlatformDisplayEXT"));
    native_->display = get_platform_display(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
    if (native_->display == EGL_NO_DISPLAY) throw std::runtime_error(egl_error("eglGetPlatformDisplayEXT(surfaceless)"));
    EGLint major = 0, minor = 0;
    if (eglInitialize(native_->display, &major, &minor) != EGL_TRUE) throw std::runtime_error(egl_error("eglInitialize"));
    if (eglBindAPI(EGL_OPENGL_API) != EGL_TRUE) throw std::runtime_error(egl_error("eglBindAPI(OpenGL)"));
    const EGLint attribs[] = {
        EGL_CONTEXT_MAJOR_VERSION,           3,       EGL_CONTEXT_MINOR_VERSION, 3, EGL_CONTEXT_OPENGL_PROFILE_MASK,
        EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT, EGL_NONE};
    // No config and no surface: EGL_KHR_no_config_context and EGL_KHR_surfaceless_context, both in Mesa.
    native_->egl = eglCreateContext(native_->display, EGL_NO_CONFIG_KHR, EGL_NO_CONTEXT, attribs);
    if (native_->egl == EGL_NO_CONTEXT) throw std::runtime_error(egl_error("eglCreateContext(OpenGL 3.3 core)"));
  }
  make_current();
#if BINPICK_HAVE_OSMESA
  gl_.load(backend == RenderBackend::kOsMesa ? osmesa_proc : egl_proc, to_string(backend));
#else
  gl_.load(egl_proc, to_string(backend));
#endif
  spdlog::debug("render: {} back end, OpenGL {} / {}", to_string(backend),
                reinterpret_cast<const char*>(gl_.GetString(GL_VERSION)),
                reinterpret_cast<const char*>(gl_.GetString(GL_RENDERER)));
}

GlContext::~GlContext() {
  if (t_bound == this) release();
}

void GlContext::make_current() {
  if (t_bound == this) return;
  if (t_bound != nullptr) t_bound->release();
  if (backend_ == RenderBackend::kOsMesa) {
#if BINPICK_HAVE_OSMESA
    if (!OSMesaMakeCurrent(native_->osmesa, native_->osmesa_buffer, GL_UNSIGNED_BYTE, 1, 1))
      throw std::runtime_error("render: OSMesaMakeCurrent failed");
#endif
  } else if (eglMakeCurrent(native_->display, EGL_NO_SURFACE, EGL_NO_SURFACE, native_->egl) != EGL_TRUE) {
    throw std::runtime_error(egl_error("eglMakeCurrent"));
  }
  t_bound = this;
}

void GlContext::release() {
  if (backend_ == RenderBackend::kEgl) eglMakeCurrent(native_->display, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
#if BINPICK_HAVE_OSMESA
  if (backend_ == RenderBackend::kOsMesa) OSMesaMakeCurrent(nullptr, nullptr, 0, 0, 0);
#endif
  t_bound = nullptr;
}

}  // namespace binpick::render_detail
