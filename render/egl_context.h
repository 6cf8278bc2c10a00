#pragma once
// A headless OpenGL 4.5 core context through EGL, without any window system.
//
// Platforms are tried in order (default: Mesa's surfaceless platform, then the EGL device
// platform that NVIDIA GPU machines use). If none yields a context, the constructor throws
// core::InputError naming every platform tried and why it failed. The context owns its
// EGLDisplay reference (displays are reference counted process-wide, because eglTerminate
// would otherwise tear down a display that another context in the process still uses).
// On a machine with both Mesa and a vendor driver (NVIDIA), the surfaceless platform yields
// Mesa's software rasteriser: ask for {kDevice} (CLI: --egl-platform device) to get the GPU.
#include <string>
#include <string_view>
#include <vector>

namespace host3r::render {

enum class EglPlatform { kSurfaceless, kDevice };

std::string_view egl_platform_name(EglPlatform platform);
// Parses "surfaceless" | "device" | "auto" (= both, in the default order), or a comma list;
// throws core::InputError naming the value otherwise.
std::vector<EglPlatform> parse_egl_platforms(std::string_view text);

struct ContextOptions {
  std::vector<EglPlatform> platforms = {EglPlatform::kSurfaceless, EglPlatform::kDevice};
  // For the device platform: which EGL device to use (-1: the first that gives a context).
  int device_index = -1;
  int gl_major = 4;
  int gl_minor = 5;
};

// Frees the calling thread's EGL state (eglReleaseThread). A thread that made contexts current
// and ends without it leaves that state allocated; call it last, after the thread's contexts are
// destroyed (a context still current on the thread is released as well).
void release_egl_thread();

class EglContext {
 public:
  explicit EglContext(const ContextOptions& options = {});
  ~EglContext();
  EglContext(const EglContext&) = delete;
  EglContext& operator=(const EglContext&) = delete;

  // Makes this context current on the calling thread (no-op if it already is).
  void make_current() const;

  EglPlatform platform() const { return platform_; }
  // GL_RENDERER / GL_VERSION strings, e.g. "llvmpipe (LLVM 15.0.6, 256 bits)".
  const std::string& renderer() const { return renderer_; }
  const std::string& version() const { return version_; }
  // One line for logs: platform, renderer, version.
  std::string describe() const;

 private:
  void* display_ = nullptr;  // EGLDisplay
  void* context_ = nullptr;  // EGLContext
  EglPlatform platform_ = EglPlatform::kSurfaceless;
  std::string renderer_;
  std::string version_;
};

}  // namespace host3r::render
