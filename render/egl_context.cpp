#include "render/egl_context.h"

#include <epoxy/egl.h>
#include <epoxy/gl.h>
#include <fmt/format.h>

#include <cstring>
#include <map>
#include <mutex>

#include "core/util/check.h"
#include "core/util/log.h"

namespace host3r::render {
namespace {

std::string egl_error_name(EGLint code) {
  switch (code) {
    case EGL_SUCCESS: return "EGL_SUCCESS";
    case EGL_NOT_INITIALIZED: return "EGL_NOT_INITIALIZED";
    case EGL_BAD_ACCESS: return "EGL_BAD_ACCESS";
    case EGL_BAD_ALLOC: return "EGL_BAD_ALLOC";
    case EGL_BAD_ATTRIBUTE: return "EGL_BAD_ATTRIBUTE";
    case EGL_BAD_CONFIG: return "EGL_BAD_CONFIG";
    case EGL_BAD_CONTEXT: return "EGL_BAD_CONTEXT";
    case EGL_BAD_DISPLAY: return "EGL_BAD_DISPLAY";
    case EGL_BAD_MATCH: return "EGL_BAD_MATCH";
    case EGL_BAD_PARAMETER: return "EGL_BAD_PARAMETER";
    default: return fmt::format("EGL error 0x{:04x}", code);
  }
}

bool has_extension(const char* list, const char* name) {
  if (list == nullptr) return false;
  const size_t n = std::strlen(name);
  for (const char* p = list; (p = std::strstr(p, name)) != nullptr; p += n) {
    if ((p == list || p[-1] == ' ') && (p[n] == ' ' || p[n] == '\0')) return true;
  }
  return false;
}

// eglTerminate is per display, not per user: count users so the last one terminates.
std::mutex g_display_mutex;
std::map<EGLDisplay, int> g_display_users;

bool acquire_display(EGLDisplay display, std::string* why) {
  std::lock_guard lock(g_display_mutex);
  int& users = g_display_users[display];
  if (users == 0) {
    EGLint major = 0, minor = 0;
    if (!eglInitialize(display, &major, &minor)) {
      *why = "eglInitialize failed: " + egl_error_name(eglGetError());
      g_display_users.erase(display);
      return false;
    }
  }
  ++users;
  return true;
}

void release_display(EGLDisplay display) {
  std::lock_guard lock(g_display_mutex);
  auto it = g_display_users.find(display);
  if (it == g_display_users.end()) return;
  if (--it->second == 0) {
    eglTerminate(display);
    g_display_users.erase(it);
  }
}

// Creates a context on an initialised display; returns EGL_NO_CONTEXT and sets *why on failure.
EGLContext create_context(EGLDisplay display, const ContextOptions& options, std::string* why) {
  const char* extensions = eglQueryString(display, EGL_EXTENSIONS);
  if (!has_extension(extensions, "EGL_KHR_surfaceless_context")) {
    *why = "display lacks EGL_KHR_surfaceless_context";
    return EGL_NO_CONTEXT;
  }
  if (!eglBindAPI(EGL_OPENGL_API)) {
    *why = "eglBindAPI(EGL_OPENGL_API) failed: " + egl_error_name(eglGetError());
    return EGL_NO_CONTEXT;
  }
  EGLConfig config = EGL_NO_CONFIG_KHR;
  if (!has_extension(extensions, "EGL_KHR_no_config_context")) {
    const EGLint config_attribs[] = {EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT, EGL_NONE};
    EGLint count = 0;
    if (!eglChooseConfig(display, config_attribs, &config, 1, &count) || count == 0) {
      *why = "no EGL config with EGL_OPENGL_BIT";
      return EGL_NO_CONTEXT;
    }
  }
  const EGLint context_attribs[] = {EGL_CONTEXT_MAJOR_VERSION, options.gl_major,
                                    EGL_CONTEXT_MINOR_VERSION, options.gl_minor,
                                    EGL_CONTEXT_OPENGL_PROFILE_MASK, EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT,
                                    EGL_NONE};
  EGLContext context = eglCreateContext(display, config, EGL_NO_CONTEXT, context_attribs);
  if (context == EGL_NO_CONTEXT) {
    *why = fmt::format("eglCreateContext(OpenGL {}.{} core) failed: {}", options.gl_major, options.gl_minor,
                       egl_error_name(eglGetError()));
    return EGL_NO_CONTEXT;
  }
  if (!eglMakeCurrent(display, EGL_NO_SURFACE, EGL_NO_SURFACE, context)) {
    *why = "eglMakeCurrent(surfaceless) failed: " + egl_error_name(eglGetError());
    eglDestroyContext(display, context);
    return EGL_NO_CONTEXT;
  }
  return context;
}

}  // namespace

std::string_view egl_platform_name(EglPlatform platform) {
  switch (platform) {
    case EglPlatform::kSurfaceless: return "surfaceless";
    case EglPlatform::kDevice: return "device";
  }
  return "?";
}

std::vector<EglPlatform> parse_egl_platforms(std::string_view text) {
  std::vector<EglPlatform> out;
  size_t start = 0;
  while (start <= text.size()) {
    const size_t end = std::min(text.find(',', start), text.size());
    const std::string_view item = text.substr(start, end - start);
    if (item == "surfaceless") {
      out.push_back(EglPlatform::kSurfaceless);
    } else if (item == "device") {
      out.push_back(EglPlatform::kDevice);
    } else if (item == "auto") {
      out.push_back(EglPlatform::kSurfaceless);
      out.push_back(EglPlatform::kDevice);
    } else {
      core::throw_input_error("EGL platform '{}': expected surfaceless, device or auto (comma-separated list)", item);
    }
    start = end + 1;
  }
  return out;
}

EglContext::EglContext(const ContextOptions& options) {
  std::vector<std::string> tried;
  const char* client_extensions = eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
  auto try_display = [&](EGLDisplay display, EglPlatform platform, const std::string& label) {
    if (display == EGL_NO_DISPLAY) {
      tried.push_back(label + ": eglGetPlatformDisplayEXT failed: " + egl_error_name(eglGetError()));
      return false;
    }
    std::string why;
    if (!acquire_display(display, &why)) {
      tried.push_back(label + ": " + why);
      return false;
    }
    EGLContext context = create_context(display, options, &why);
    if (context == EGL_NO_CONTEXT) {
      tried.push_back(label + ": " + why);
      release_display(display);
      return false;
    }
    display_ = display;
    context_ = context;
    platform_ = platform;
    return true;
  };

  for (EglPlatform platform : options.platforms) {
    if (platform == EglPlatform::kSurfaceless) {
      if (!has_extension(client_extensions, "EGL_MESA_platform_surfaceless")) {
        tried.push_back("surfaceless: client extension EGL_MESA_platform_surfaceless missing");
        continue;
      }
      if (try_display(eglGetPlatformDisplayEXT(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr),
                      platform, "surfaceless")) {
        break;
      }
    } else {
      if (!has_extension(client_extensions, "EGL_EXT_platform_device") ||
          !has_extension(client_extensions, "EGL_EXT_device_enumeration")) {
        tried.push_back("device: client extensions EGL_EXT_platform_device / EGL_EXT_device_enumeration missing");
        continue;
      }
      EGLint count = 0;
      eglQueryDevicesEXT(0, nullptr, &count);
      std::vector<EGLDeviceEXT> devices(static_cast<size_t>(std::max(count, 0)));
      if (count > 0) eglQueryDevicesEXT(count, devices.data(), &count);
      if (options.device_index >= count) {
        tried.push_back(fmt::format("device: index {} requested but {} EGL device(s) found", options.device_index, count));
        continue;
      }
      if (count == 0) {
        tried.push_back("device: no EGL devices found");
        continue;
      }
      bool done = false;
      for (int i = 0; i < count && !done; ++i) {
        if (options.device_index >= 0 && i != options.device_index) continue;
        done = try_display(eglGetPlatformDisplayEXT(EGL_PLATFORM_DEVICE_EXT, devices[static_cast<size_t>(i)], nullptr),
                           platform, fmt::format("device {}", i));
      }
      if (done) break;
    }
  }
  if (context_ == nullptr) {
    std::string list;
    for (const auto& t : tried) list += "\n  - " + t;
    if (options.platforms.empty()) list = " (no platform given)";
    core::throw_input_error("no EGL platform gave an OpenGL {}.{} core context; tried:{}", options.gl_major,
                            options.gl_minor, list);
  }
  const auto* renderer = reinterpret_cast<const char*>(glGetString(GL_RENDERER));
  const auto* version = reinterpret_cast<const char*>(glGetString(GL_VERSION));
  renderer_ = renderer ? renderer : "?";
  version_ = version ? version : "?";
  HOST3R_LOG_DEBUG("EGL context: {}", describe());
}

void release_egl_thread() { eglReleaseThread(); }

EglContext::~EglContext() {
  if (context_ == nullptr) return;
  if (eglGetCurrentContext() == context_) eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
  eglDestroyContext(display_, context_);
  release_display(display_);
}

void EglContext::make_current() const {
  if (eglGetCurrentContext() == context_) return;
  if (!eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, context_)) {
    HOST3R_CHECK_MSG(false, "eglMakeCurrent failed: {}", egl_error_name(eglGetError()));
  }
}

std::string EglContext::describe() const {
  return fmt::format("EGL {} platform, {}, OpenGL {}", egl_platform_name(platform_), renderer_, version_);
}

}  // namespace host3r::render
