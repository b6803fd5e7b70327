// The OpenGL 3.3 entry points the renderer uses, as a table of pointers the
// GL context fills (from libOSMesa or through eglGetProcAddress), so the
// library links against no GL library and a missing one is an error a user
// can act on.
#pragma once

#ifndef GL_GLEXT_PROTOTYPES
#define GL_GLEXT_PROTOTYPES 1  // declarations only: decltype gives each pointer's type
#endif
#include <GL/gl.h>
#include <GL/glext.h>

#include <string>
#include <vector>

namespace formation::render::internal {

#define FORMATION_GL_FUNCTIONS(X)                                                                         \
  X(glGetString) X(glGetIntegerv) X(glGetError) X(glViewport) X(glClearColor) X(glClear) X(glEnable)      \
  X(glDisable) X(glBlendFunc) X(glBlendFuncSeparate) X(glDepthFunc) X(glDepthMask) X(glPolygonOffset)     \
  X(glReadPixels) X(glPixelStorei) X(glDrawArrays) X(glDrawElements) X(glFinish)            \
  X(glGenBuffers) X(glBindBuffer) X(glBufferData) X(glBufferSubData) X(glDeleteBuffers)                  \
  X(glGenVertexArrays) X(glBindVertexArray) X(glDeleteVertexArrays) X(glEnableVertexAttribArray)          \
  X(glDisableVertexAttribArray) X(glVertexAttribPointer) X(glVertexAttrib3f) X(glCreateShader)            \
  X(glShaderSource) X(glCompileShader) X(glGetShaderiv) X(glGetShaderInfoLog) X(glCreateProgram)           \
  X(glAttachShader) X(glBindAttribLocation) X(glLinkProgram) X(glGetProgramiv) X(glGetProgramInfoLog)     \
  X(glUseProgram) X(glDeleteShader) X(glDeleteProgram) X(glGetUniformLocation) X(glUniformMatrix4fv)       \
  X(glUniformMatrix3fv) X(glUniform4fv) X(glUniform3fv) X(glUniform2f) X(glUniform1f) X(glUniform1i)      \
  X(glGenFramebuffers) X(glBindFramebuffer) X(glFramebufferRenderbuffer) X(glCheckFramebufferStatus)       \
  X(glGenRenderbuffers) X(glBindRenderbuffer) X(glRenderbufferStorage) X(glRenderbufferStorageMultisample) \
  X(glBlitFramebuffer) X(glDeleteFramebuffers) X(glDeleteRenderbuffers) X(glGenTextures) X(glBindTexture)  \
  X(glTexImage2D) X(glTexParameteri) X(glActiveTexture) X(glDeleteTextures) X(glReadBuffer)                \
  X(glScissor) X(glFramebufferTexture2D)

struct GlApi {
#define FORMATION_GL_MEMBER(name) decltype(&::name) name = nullptr;
  FORMATION_GL_FUNCTIONS(FORMATION_GL_MEMBER)
#undef FORMATION_GL_MEMBER
};

// Fills every entry of `api` from `resolve(name)`; returns the names it did not find.
template <typename Resolve>
std::vector<std::string> ResolveGl(GlApi& api, Resolve&& resolve) {
  std::vector<std::string> missing;
#define FORMATION_GL_RESOLVE(name)                                  \
  api.name = reinterpret_cast<decltype(api.name)>(resolve(#name)); \
  if (!api.name) missing.emplace_back(#name);
  FORMATION_GL_FUNCTIONS(FORMATION_GL_RESOLVE)
#undef FORMATION_GL_RESOLVE
  return missing;
}

// "a, b, c".
std::string JoinNames(const std::vector<std::string>& names);

}  // namespace formation::render::internal
