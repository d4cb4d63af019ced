// Private to render/: the OpenGL entry points the renderer calls, loaded through the back end's own
// GetProcAddress. OSMesa and libEGL (GLVND) both export gl* symbols with different dispatch, so
// calling through a table per context keeps the two back ends apart in one process.
#pragma once

#include <GL/gl.h>
#include <GL/glext.h>

namespace binpick::render_detail {

// X(return type, name, parameter list) for every GL function used in render/.
#define BINPICK_GL_FUNCTIONS(X)                                                          \
  X(void, AttachShader, (GLuint, GLuint))                                                \
  X(void, BindBuffer, (GLenum, GLuint))                                                  \
  X(void, BindFramebuffer, (GLenum, GLuint))                                             \
  X(void, BindRenderbuffer, (GLenum, GLuint))                                            \
  X(void, BindVertexArray, (GLuint))                                                     \
  X(void, BufferData, (GLenum, GLsizeiptr, const void*, GLenum))                         \
  X(GLenum, CheckFramebufferStatus, (GLenum))                                            \
  X(void, Clear, (GLbitfield))                                                           \
  X(void, ClearBufferfv, (GLenum, GLint, const GLfloat*))                                \
  X(void, ClearBufferuiv, (GLenum, GLint, const GLuint*))                                \
  X(void, ClearDepth, (GLdouble))                                                        \
  X(void, CompileShader, (GLuint))                                                       \
  X(GLuint, CreateProgram, ())                                                           \
  X(GLuint, CreateShader, (GLenum))                                                      \
  X(void, CullFace, (GLenum))                                                            \
  X(void, DeleteBuffers, (GLsizei, const GLuint*))                                       \
  X(void, DeleteFramebuffers, (GLsizei, const GLuint*))                                  \
  X(void, DeleteProgram, (GLuint))                                                       \
  X(void, DeleteRenderbuffers, (GLsizei, const GLuint*))                                 \
  X(void, DeleteShader, (GLuint))                                                        \
  X(void, DeleteVertexArrays, (GLsizei, const GLuint*))                                  \
  X(void, DepthFunc, (GLenum))                                                           \
  X(void, Disable, (GLenum))                                                             \
  X(void, DrawArrays, (GLenum, GLint, GLsizei))                                          \
  X(void, DrawBuffers, (GLsizei, const GLenum*))                                         \
  X(void, DrawElements, (GLenum, GLsizei, GLenum, const void*))                          \
  X(void, Enable, (GLenum))                                                              \
  X(void, EnableVertexAttribArray, (GLuint))                                             \
  X(void, FramebufferRenderbuffer, (GLenum, GLenum, GLenum, GLuint))                     \
  X(void, Finish, ())                                                                    \
  X(void, FrontFace, (GLenum))                                                           \
  X(void, GenBuffers, (GLsizei, GLuint*))                                                \
  X(void, GenFramebuffers, (GLsizei, GLuint*))                                           \
  X(void, GenRenderbuffers, (GLsizei, GLuint*))                                          \
  X(void, GenVertexArrays, (GLsizei, GLuint*))                                           \
  X(GLenum, GetError, ())                                                                \
  X(void, GetIntegerv, (GLenum, GLint*))                                                 \
  X(void, GetProgramInfoLog, (GLuint, GLsizei, GLsizei*, GLchar*))                       \
  X(void, GetProgramiv, (GLuint, GLenum, GLint*))                                        \
  X(void, GetShaderInfoLog, (GLuint, GLsizei, GLsizei*, GLchar*))                        \
  X(void, GetShaderiv, (GLuint, GLenum, GLint*))                                         \
  X(const GLubyte*, GetString, (GLenum))                                                 \
  X(GLint, GetUniformLocation, (GLuint, const GLchar*))                                  \
  X(void, LinkProgram, (GLuint))                                                         \
  X(void, PixelStorei, (GLenum, GLint))                                                  \
  X(void, ReadBuffer, (GLenum))                                                          \
  X(void, ReadPixels, (GLint, GLint, GLsizei, GLsizei, GLenum, GLenum, void*))           \
  X(void, RenderbufferStorage, (GLenum, GLenum, GLsizei, GLsizei))                       \
  X(void, Scissor, (GLint, GLint, GLsizei, GLsizei))                                     \
  X(void, ShaderSource, (GLuint, GLsizei, const GLchar* const*, const GLint*))           \
  X(void, Uniform1ui, (GLint, GLuint))                                                   \
  X(void, UniformMatrix4fv, (GLint, GLsizei, GLboolean, const GLfloat*))                 \
  X(void, UseProgram, (GLuint))                                                          \
  X(void, VertexAttribPointer, (GLuint, GLint, GLenum, GLboolean, GLsizei, const void*)) \
  X(void, Viewport, (GLint, GLint, GLsizei, GLsizei))

/// One context's GL entry points (glFoo is `Foo`).
struct GlApi {
#define BINPICK_GL_MEMBER(ret, name, params) ret(GLAPIENTRY* name) params = nullptr;
  BINPICK_GL_FUNCTIONS(BINPICK_GL_MEMBER)
#undef BINPICK_GL_MEMBER

  using Proc = void (*)();
  using GetProcAddress = Proc (*)(const char* name);
  /// Loads every entry point. @throws std::runtime_error naming the first one the back end lacks.
  void load(GetProcAddress get, const char* backend);
};

}  // namespace binpick::render_detail
