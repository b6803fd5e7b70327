// The EGL backend: a context on Mesa's surfaceless platform
// (EGL_MESA_platform_surfaceless), with no window system and no surface.
// Mesa runs it on llvmpipe without a GPU, or on the GPU's render node when
// there is one. It outlives OSMesa, which Mesa removed in release 25.1.
#include "internal/gl_context.h"

#include <dlfcn.h>

#include <cstdlib>
#include <cstring>
#include <map>
#include <mutex>
#include <vector>

#include "formation/render/render_error.h"

#if FORMATION_HAVE_EGL
#include <EGL/egl.h>
#include <EGL/eglext.h>
#endif

namespace formation::render::internal {

#if FORMATION_HAVE_EGL
namespace {

struct EglApi {
  decltype(&::eglGetProcAddress) eglGetProcAddress = nullptr;
  decltype(&::eglQueryString) eglQueryString = nullptr;
  decltype(&::eglGetError) eglGetError = nullptr;
  decltype(&::eglInitialize) eglInitialize = nullptr;
  decltype(&::eglBindAPI) eglBindAPI = nullptr;
  decltype(&::eglChooseConfig) eglChooseConfig = nullptr;
  decltype(&::eglCreateContext) eglCreateContext = nullptr;
  decltype(&::eglDestroyContext) eglDestroyContext = nullptr;
  decltype(&::eglMakeCurrent) eglMakeCurrent = nullptr;
  PFNEGLGETPLATFORMDISPLAYEXTPROC eglGetPlatformDisplayEXT = nullptr;
  EGLDisplay display = EGL_NO_DISPLAY;  // the surfaceless display, initialised once
  bool no_config = false;               // EGL_KHR_no_config_context
  GlApi gl;
  std::string library;
};

std::string Hex(unsigned value) {
  char b[16];
  std::snprintf(b, sizeof b, "0x%x", value);
  return b;
}

bool HasExtension(const char* list, const char* name) {
  if (!list) return false;
  const std::size_t n = std::strlen(name);
  for (const char* p = list; (p = std::strstr(p, name)) != nullptr; p += n)
    if ((p == list || p[-1] == ' ') && (p[n] == ' ' || p[n] == '\0')) return true;
  return false;
}

constexpr const char* kInstall =
    "install the Debian packages libegl1 and libegl-mesa0 (scripts/setup.sh installs libegl-dev), or use OSMesa "
    "(--gl osmesa)";

std::unique_ptr<EglApi> Load(const std::string& requested) {
  std::string name = requested;
  if (name.empty())
    if (const char* env = std::getenv("FORMATION_EGL"); env && *env) name = env;
  if (name.empty()) name = "libEGL.so.1";
  void* handle = dlopen(name.c_str(), RTLD_NOW | RTLD_LOCAL);
  if (!handle) {
    const char* e = dlerror();
    throw RenderError(std::string("off-screen rendering through EGL needs libEGL, which could not be loaded (") +
                      (e ? e : name.c_str()) + "): " + kInstall);
  }
  auto api = std::make_unique<EglApi>();
  api->library = name;
  std::vector<std::string> missing;
  auto resolve = [&](const char* symbol, auto& out) {
    out = reinterpret_cast<std::remove_reference_t<decltype(out)>>(dlsym(handle, symbol));
    if (!out) missing.emplace_back(symbol);
  };
  resolve("eglGetProcAddress", api->eglGetProcAddress);
  resolve("eglQueryString", api->eglQueryString);
  resolve("eglGetError", api->eglGetError);
  resolve("eglInitialize", api->eglInitialize);
  resolve("eglBindAPI", api->eglBindAPI);
  resolve("eglChooseConfig", api->eglChooseConfig);
  resolve("eglCreateContext", api->eglCreateContext);
  resolve("eglDestroyContext", api->eglDestroyContext);
  resolve("eglMakeCurrent", api->eglMakeCurrent);
  if (!missing.empty()) {
    dlclose(handle);
    throw RenderError(name + " lacks EGL functions (" + JoinNames(missing) + "): " + kInstall);
  }
  const char* client = api->eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
  if (!HasExtension(client, "EGL_MESA_platform_surfaceless") || !HasExtension(client, "EGL_EXT_platform_base"))
    throw RenderError(name + " offers no surfaceless platform (EGL_MESA_platform_surfaceless): " + kInstall);
  api->eglGetPlatformDisplayEXT =
      reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(api->eglGetProcAddress("eglGetPlatformDisplayEXT"));
  if (!api->eglGetPlatformDisplayEXT) throw RenderError(name + ": no eglGetPlatformDisplayEXT: " + std::string(kInstall));
  api->display = api->eglGetPlatformDisplayEXT(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
  EGLint major = 0, minor = 0;
  if (api->display == EGL_NO_DISPLAY || !api->eglInitialize(api->display, &major, &minor))
    throw RenderError(name + ": the surfaceless EGL display cannot be initialised (EGL error " +
                      Hex(static_cast<unsigned>(api->eglGetError())) + "): " + kInstall);
  const char* extensions = api->eglQueryString(api->display, EGL_EXTENSIONS);
  if (!HasExtension(extensions, "EGL_KHR_surfaceless_context"))
    throw RenderError(name + ": the EGL display cannot make a context current without a surface "
                             "(EGL_KHR_surfaceless_context): " + std::string(kInstall));
  api->no_config = HasExtension(extensions, "EGL_KHR_no_config_context");
  // GL functions: eglGetProcAddress gives core ones too (EGL_KHR_client_get_all_proc_addresses);
  // otherwise the GL library of the same vendor-neutral dispatch.
  void* opengl = nullptr;
  const bool all = HasExtension(client, "EGL_KHR_client_get_all_proc_addresses");
  auto find = [&](const char* symbol) -> void* {
    if (all)
      if (auto p = api->eglGetProcAddress(symbol)) return reinterpret_cast<void*>(p);
    if (!opengl) opengl = dlopen("libOpenGL.so.0", RTLD_NOW | RTLD_LOCAL);
    void* p = opengl ? dlsym(opengl, symbol) : nullptr;
    if (!p && !all) p = reinterpret_cast<void*>(api->eglGetProcAddress(symbol));
    return p;
  };
  missing = ResolveGl(api->gl, find);
  if (!missing.empty())
    throw RenderError(name + ": OpenGL functions the renderer needs are missing (" + JoinNames(missing) + "): " +
                      kInstall);
  return api;  // the handle and the display stay open for the process
}

const EglApi& LoadOnce(const std::string& library) {
  static std::mutex mutex;
  static std::map<std::string, std::unique_ptr<EglApi>> loaded;
  std::lock_guard lock(mutex);
  auto it = loaded.find(library);
  if (it != loaded.end()) return *it->second;
  std::unique_ptr<EglApi> api = Load(library);
  return *loaded.emplace(library, std::move(api)).first->second;
}

class EglContext final : public GlContext {
 public:
  explicit EglContext(const std::string& library) : api_(LoadOnce(library)) {
    gl_ = api_.gl;
    backend_ = GlBackend::kEgl;
    library_ = api_.library;
    if (!api_.eglBindAPI(EGL_OPENGL_API))
      throw RenderError(library_ + ": EGL offers no desktop OpenGL (eglBindAPI): " + std::string(kInstall));
    // A config is only needed for its format: the renderer draws into its own framebuffers.
    const EGLint want[] = {EGL_SURFACE_TYPE, EGL_PBUFFER_BIT, EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT,
                           EGL_RED_SIZE, 8, EGL_GREEN_SIZE, 8, EGL_BLUE_SIZE, 8, EGL_NONE};
    EGLConfig config = nullptr;
    EGLint count = 0;
    if (!api_.eglChooseConfig(api_.display, want, &config, 1, &count) || count < 1) {
      if (!api_.no_config)
        throw RenderError(library_ + ": no EGL config for desktop OpenGL on the surfaceless display: " +
                          std::string(kInstall));
      config = EGL_NO_CONFIG_KHR;
    }
    const EGLint core[] = {EGL_CONTEXT_MAJOR_VERSION, 3, EGL_CONTEXT_MINOR_VERSION, 3,
                           EGL_CONTEXT_OPENGL_PROFILE_MASK, EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT, EGL_NONE};
    context_ = api_.eglCreateContext(api_.display, config, EGL_NO_CONTEXT, core);
    if (context_ == EGL_NO_CONTEXT) context_ = api_.eglCreateContext(api_.display, config, EGL_NO_CONTEXT, nullptr);
    if (context_ == EGL_NO_CONTEXT)
      throw RenderError(library_ + ": EGL could not create an OpenGL context (EGL error " +
                        Hex(static_cast<unsigned>(api_.eglGetError())) + "); OpenGL 3.3 is needed");
    MakeCurrent();
  }
  ~EglContext() override {
    api_.eglMakeCurrent(api_.display, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
    api_.eglDestroyContext(api_.display, context_);  // frees every object of the context
  }
  void MakeCurrent() override {
    if (!api_.eglMakeCurrent(api_.display, EGL_NO_SURFACE, EGL_NO_SURFACE, context_))
      throw RenderError("EGL: cannot make the rendering context current (EGL error " +
                        Hex(static_cast<unsigned>(api_.eglGetError())) + ")");
  }

 private:
  const EglApi& api_;
  EGLContext context_ = EGL_NO_CONTEXT;
};

}  // namespace

bool EglBuilt() { return true; }

std::unique_ptr<GlContext> CreateEglContext(const std::string& library) { return std::make_unique<EglContext>(library); }

#else

bool EglBuilt() { return false; }

std::unique_ptr<GlContext> CreateEglContext(const std::string&) {
  throw RenderError(
      "this build has no EGL backend (EGL/egl.h was not found when it was built): install libegl-dev and rebuild, "
      "or use OSMesa (--gl osmesa)");
}

#endif

}  // namespace formation::render::internal
