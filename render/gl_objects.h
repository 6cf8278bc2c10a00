#pragma once
// RAII owners for OpenGL object names (STYLE.md rule 5). Each owner deletes its object when
// destroyed; the owning EGL context must be current at that point (Renderer guarantees it).
// Move-only. Requires a current context to create.
#include <epoxy/gl.h>

#include <string>
#include <string_view>
#include <utility>

namespace host3r::render {

enum class GlKind { kBuffer, kTexture, kFramebuffer, kRenderbuffer, kVertexArray, kProgram, kShader };

class GlObject {
 public:
  GlObject() = default;
  // Creates a new object of that kind (glCreate* named-object functions of GL 4.5).
  // For kTexture use GlObject::texture(target), for kShader GlObject::shader(type).
  explicit GlObject(GlKind kind);
  static GlObject texture(GLenum target);
  static GlObject shader(GLenum type);
  ~GlObject() { reset(); }
  GlObject(GlObject&& other) noexcept : kind_(other.kind_), id_(std::exchange(other.id_, 0)) {}
  GlObject& operator=(GlObject&& other) noexcept {
    if (this != &other) {
      reset();
      kind_ = other.kind_;
      id_ = std::exchange(other.id_, 0);
    }
    return *this;
  }
  GlObject(const GlObject&) = delete;
  GlObject& operator=(const GlObject&) = delete;

  GLuint id() const { return id_; }
  explicit operator bool() const { return id_ != 0; }
  void reset();

 private:
  GlObject(GlKind kind, GLuint id) : kind_(kind), id_(id) {}
  GlKind kind_ = GlKind::kBuffer;
  GLuint id_ = 0;
};

// A fence sync object (glFenceSync), deleted on destruction.
class GlFence {
 public:
  GlFence() = default;
  ~GlFence() { reset(); }
  GlFence(GlFence&& other) noexcept : sync_(std::exchange(other.sync_, nullptr)) {}
  GlFence& operator=(GlFence&& other) noexcept {
    if (this != &other) {
      reset();
      sync_ = std::exchange(other.sync_, nullptr);
    }
    return *this;
  }
  GlFence(const GlFence&) = delete;
  GlFence& operator=(const GlFence&) = delete;

  void insert();    // replaces any previous fence
  void wait();      // blocks until the GPU passed the fence; no-op if none
  void reset();

 private:
  GLsync sync_ = nullptr;
};

// Compiles and links a program from vertex + fragment sources. On a compile or link error
// aborts with the info log and the failing source (shaders are part of the library, so a
// failure is an internal error, not bad input).
GlObject link_program(std::string_view vertex_source, std::string_view fragment_source, std::string_view label);

// Aborts naming `what` and the error code if glGetError reports an error.
void check_gl(const char* what);

}  // namespace host3r::render
