// The OSMesa backend: libOSMesa renders into a buffer in memory (llvmpipe).
#include "internal/gl_context.h"

#include <dlfcn.h>

#include <cstdlib>
#include <map>
#include <mutex>
#include <vector>

#include "formation/render/render_error.h"

#if FORMATION_HAVE_OSMESA
#include <GL/osmesa.h>
#endif

namespace formation::render::internal {

#if FORMATION_HAVE_OSMESA
namespace {

struct OsMesaApi {
  decltype(&::OSMesaCreateContextAttribs) OSMesaCreateContextAttribs = nullptr;
  decltype(&::OSMesaCreateContextExt) OSMesaCreateContextExt = nullptr;
  decltype(&::OSMesaMakeCurrent) OSMesaMakeCurrent = nullptr;
  decltype(&::OSMesaDestroyContext) OSMesaDestroyContext = nullptr;
  decltype(&::OSMesaGetProcAddress) OSMesaGetProcAddress = nullptr;
  GlApi gl;
  std::string library;
};

std::unique_ptr<OsMesaApi> Load(const std::string& requested) {
  std::vector<std::string> candidates;
  if (!requested.empty()) {
    candidates.push_back(requested);
  } else if (const char* env = std::getenv("FORMATION_OSMESA"); env && *env) {
    candidates.emplace_back(env);
  } else {
    candidates = {"libOSMesa.so.8", "libOSMesa.so.6", "libOSMesa.so"};
  }
  std::string errors;
  for (const std::string& name : candidates) {
    void* handle = dlopen(name.c_str(), RTLD_NOW | RTLD_LOCAL);
    if (!handle) {
      const char* e = dlerror();
      errors += std::string(errors.empty() ? "" : "; ") + (e ? e : name);
      continue;
    }
    auto api = std::make_unique<OsMesaApi>();
    api->library = name;
    std::vector<std::string> missing;
    auto find = [&](const char* symbol) {
      void* p = dlsym(handle, symbol);
      if (!p && api->OSMesaGetProcAddress) p = reinterpret_cast<void*>(api->OSMesaGetProcAddress(symbol));
      return p;
    };
    auto resolve = [&](const char* symbol, auto& out) {
      out = reinterpret_cast<std::remove_reference_t<decltype(out)>>(find(symbol));
      if (!out) missing.emplace_back(symbol);
    };
    resolve("OSMesaGetProcAddress", api->OSMesaGetProcAddress);
    resolve("OSMesaMakeCurrent", api->OSMesaMakeCurrent);
    resolve("OSMesaDestroyContext", api->OSMesaDestroyContext);
    // Context creation needs one of the two constructors.
    api->OSMesaCreateContextAttribs =
        reinterpret_cast<decltype(api->OSMesaCreateContextAttribs)>(find("OSMesaCreateContextAttribs"));
    api->OSMesaCreateContextExt = reinterpret_cast<decltype(api->OSMesaCreateContextExt)>(find("OSMesaCreateContextExt"));
    if (!api->OSMesaCreateContextAttribs && !api->OSMesaCreateContextExt) missing.emplace_back("OSMesaCreateContextExt");
    for (std::string& m : ResolveGl(api->gl, find)) missing.push_back(std::move(m));
    if (missing.empty()) return api;  // the handle stays open for the process
    dlclose(handle);
    throw RenderError(name + " lacks OpenGL functions the renderer needs (" + JoinNames(missing) +
                      "): install Debian's libosmesa6 (Mesa 20 or newer)");
  }
  throw RenderError("off-screen rendering needs OSMesa, which could not be loaded (" + errors +
                    "): install the Debian package libosmesa6 (scripts/setup.sh installs libosmesa6-dev), "
                    "or point FORMATION_OSMESA at libOSMesa.so, or use EGL (--gl egl)");
}

// Once per process and library.
const OsMesaApi& LoadOnce(const std::string& library) {
  static std::mutex mutex;
  static std::map<std::string, std::unique_ptr<OsMesaApi>> loaded;
  std::lock_guard lock(mutex);
  auto it = loaded.find(library);
  if (it != loaded.end()) return *it->second;
  std::unique_ptr<OsMesaApi> api = Load(library);  // throws: nothing is cached, the next call retries
  return *loaded.emplace(library, std::move(api)).first->second;
}

class OsMesaContext final : public GlContext {
 public:
  OsMesaContext(const std::string& library, int width, int height) : api_(LoadOnce(library)), width_(width), height_(height) {
    gl_ = api_.gl;
    backend_ = GlBackend::kOsMesa;
    library_ = api_.library;
    if (api_.OSMesaCreateContextAttribs) {
      const int attributes[] = {OSMESA_FORMAT, OSMESA_RGBA, OSMESA_DEPTH_BITS, 24, OSMESA_STENCIL_BITS, 0,
                                OSMESA_PROFILE, OSMESA_CORE_PROFILE, OSMESA_CONTEXT_MAJOR_VERSION, 3,
                                OSMESA_CONTEXT_MINOR_VERSION, 3, 0};
      context_ = api_.OSMesaCreateContextAttribs(attributes, nullptr);
    }
    if (!context_ && api_.OSMesaCreateContextExt) context_ = api_.OSMesaCreateContextExt(OSMESA_RGBA, 24, 0, 0, nullptr);
    if (!context_)
      throw RenderError("OSMesa (" + api_.library + ") could not create an OpenGL context; OpenGL 3.3 is needed");
    buffer_.assign(static_cast<std::size_t>(width) * height * 4, 0);
    MakeCurrent();
  }
  ~OsMesaContext() override {
    api_.OSMesaMakeCurrent(nullptr, nullptr, 0, 0, 0);  // release the context's framebuffer
    api_.OSMesaDestroyContext(context_);                 // frees every object of the context
  }
  void MakeCurrent() override {
    if (!api_.OSMesaMakeCurrent(context_, buffer_.data(), GL_UNSIGNED_BYTE, width_, height_))
      throw RenderError("OSMesa: cannot make the rendering context current");
  }

 private:
  const OsMesaApi& api_;
  OSMesaContext context_ = nullptr;
  std::vector<unsigned char> buffer_;  // the default framebuffer (unused: the renderer draws into its own)
  int width_, height_;
};

}  // namespace

bool OsMesaBuilt() { return true; }

std::unique_ptr<GlContext> CreateOsMesaContext(const std::string& library, int width, int height) {
  return std::make_unique<OsMesaContext>(library, width, height);
}

#else

bool OsMesaBuilt() { return false; }

std::unique_ptr<GlContext> CreateOsMesaContext(const std::string&, int, int) {
  throw RenderError(
      "this build has no OSMesa backend (GL/osmesa.h was not found when it was built): use EGL (--gl egl), or "
      "install libosmesa6-dev and rebuild");
}

#endif

}  // namespace formation::render::internal

