#include "internal/gl_api.h"

#include <dlfcn.h>

#include <cstdlib>
#include <map>
#include <memory>
#include <mutex>
#include <vector>

#include "formation/render/render_error.h"

namespace formation::render::internal {
namespace {

template <typename F>
void Resolve(void* handle, const GlApi& api, const char* name, F& out, std::vector<std::string>& missing) {
  void* p = dlsym(handle, name);
  if (!p && api.OSMesaGetProcAddress) p = reinterpret_cast<void*>(api.OSMesaGetProcAddress(name));
  out = reinterpret_cast<F>(p);
  if (!p) missing.emplace_back(name);
}

std::unique_ptr<GlApi> Load(const std::string& requested) {
  std::vector<std::string> candidates;
  if (!requested.empty()) {
    candidates.push_back(requested);
  } else if (const char* env = std::getenv("FORMATION_OSMESA"); env && *env) {
    candidates.emplace_back(env);
  } else {
    candidates = {"libOSMesa.so.8", "libOSMesa.so.6", "libOSMesa.so"};
  }
  void* handle = nullptr;
  std::string errors;
  for (const std::string& name : candidates) {
    handle = dlopen(name.c_str(), RTLD_NOW | RTLD_LOCAL);
    if (handle) {
      auto api = std::make_unique<GlApi>();
      api->library = name;
      std::vector<std::string> missing;
      Resolve(handle, *api, "OSMesaGetProcAddress", api->OSMesaGetProcAddress, missing);
      Resolve(handle, *api, "OSMesaCreateContextAttribs", api->OSMesaCreateContextAttribs, missing);
      Resolve(handle, *api, "OSMesaCreateContextExt", api->OSMesaCreateContextExt, missing);
      Resolve(handle, *api, "OSMesaMakeCurrent", api->OSMesaMakeCurrent, missing);
      Resolve(handle, *api, "OSMesaDestroyContext", api->OSMesaDestroyContext, missing);
#define FORMATION_GL_RESOLVE(name) Resolve(handle, *api, #name, api->name, missing);
      FORMATION_GL_FUNCTIONS(FORMATION_GL_RESOLVE)
#undef FORMATION_GL_RESOLVE
      // Context creation needs one of the two constructors.
      if (api->OSMesaCreateContextAttribs || api->OSMesaCreateContextExt) {
        std::erase(missing, "OSMesaCreateContextAttribs");
        std::erase(missing, "OSMesaCreateContextExt");
      }
      if (missing.empty()) return api;  // the handle stays open for the process
      std::string list;
      for (const std::string& m : missing) list += (list.empty() ? "" : ", ") + m;
      dlclose(handle);
      throw RenderError(name + " lacks OpenGL functions the renderer needs (" + list +
                        "): install Debian's libosmesa6 (Mesa 20 or newer)");
    }
    const char* e = dlerror();
    errors += std::string(errors.empty() ? "" : "; ") + (e ? e : name);
  }
  throw RenderError("off-screen rendering needs OSMesa, which could not be loaded (" + errors +
                    "): install the Debian package libosmesa6 (scripts/setup.sh installs libosmesa6-dev), "
                    "or point FORMATION_OSMESA at libOSMesa.so");
}

}  // namespace

const GlApi& LoadGl(const std::string& library) {
  static std::mutex mutex;
  static std::map<std::string, std::unique_ptr<GlApi>> loaded;
  std::lock_guard lock(mutex);
  auto it = loaded.find(library);
  if (it != loaded.end()) return *it->second;
  std::unique_ptr<GlApi> api = Load(library);  // throws: nothing is cached, the next call retries
  return *loaded.emplace(library, std::move(api)).first->second;
}

}  // namespace formation::render::internal
