// OpenGL and OSMesa entry points, loaded from libOSMesa at run time (dlopen),
// so the library links without it and its absence is an error a user can act on.
#pragma once

#ifndef GL_GLEXT_PROTOTYPES
#define GL_GLEXT_PROTOTYPES 1  // declarations only: decltype gives each pointer's type
#endif
#include <GL/osmesa.h>  // includes GL/gl.h
#include <GL/glext.h>

#include <string>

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
  decltype(&::OSMesaCreateContextAttribs) OSMesaCreateContextAttribs = nullptr;
  decltype(&::OSMesaCreateContextExt) OSMesaCreateContextExt = nullptr;
  decltype(&::OSMesaMakeCurrent) OSMesaMakeCurrent = nullptr;
  decltype(&::OSMesaDestroyContext) OSMesaDestroyContext = nullptr;
  decltype(&::OSMesaGetProcAddress) OSMesaGetProcAddress = nullptr;
#define FORMATION_GL_MEMBER(name) decltype(&::name) name = nullptr;
  FORMATION_GL_FUNCTIONS(FORMATION_GL_MEMBER)
#undef FORMATION_GL_MEMBER
  std::string library;  // what was loaded
};

// Loads libOSMesa (`library`, or $FORMATION_OSMESA, or the usual sonames)
// once per process and library; throws RenderError saying what to install.
const GlApi& LoadGl(const std::string& library);

}  // namespace formation::render::internal
