#include "render/gl_objects.h"

#include <fmt/format.h>

#include <string>
#include <vector>

#include "core/util/check.h"

namespace host3r::render {

GlObject::GlObject(GlKind kind) : kind_(kind) {
  switch (kind) {
    case GlKind::kBuffer: glCreateBuffers(1, &id_); break;
    case GlKind::kFramebuffer: glCreateFramebuffers(1, &id_); break;
    case GlKind::kRenderbuffer: glCreateRenderbuffers(1, &id_); break;
    case GlKind::kVertexArray: glCreateVertexArrays(1, &id_); break;
    case GlKind::kProgram: id_ = glCreateProgram(); break;
    case GlKind::kTexture:
    case GlKind::kShader: HOST3R_CHECK_MSG(false, "use GlObject::texture / GlObject::shader"); break;
  }
  HOST3R_CHECK_MSG(id_ != 0, "creating a GL object of kind {} failed", static_cast<int>(kind));
}

GlObject GlObject::texture(GLenum target) {
  GLuint id = 0;
  glCreateTextures(target, 1, &id);
  HOST3R_CHECK(id != 0);
  return GlObject(GlKind::kTexture, id);
}

GlObject GlObject::shader(GLenum type) {
  const GLuint id = glCreateShader(type);
  HOST3R_CHECK(id != 0);
  return GlObject(GlKind::kShader, id);
}

void GlObject::reset() {
  if (id_ == 0) return;
  switch (kind_) {
    case GlKind::kBuffer: glDeleteBuffers(1, &id_); break;
    case GlKind::kTexture: glDeleteTextures(1, &id_); break;
    case GlKind::kFramebuffer: glDeleteFramebuffers(1, &id_); break;
    case GlKind::kRenderbuffer: glDeleteRenderbuffers(1, &id_); break;
    case GlKind::kVertexArray: glDeleteVertexArrays(1, &id_); break;
    case GlKind::kProgram: glDeleteProgram(id_); break;
    case GlKind::kShader: glDeleteShader(id_); break;
  }
  id_ = 0;
}

void GlFence::insert() {
  reset();
  sync_ = glFenceSync(GL_SYNC_GPU_COMMANDS_COMPLETE, 0);
  HOST3R_CHECK(sync_ != nullptr);
}

void GlFence::wait() {
  if (sync_ == nullptr) return;
  for (;;) {
    const GLenum r = glClientWaitSync(sync_, GL_SYNC_FLUSH_COMMANDS_BIT, 1'000'000'000);
    if (r == GL_ALREADY_SIGNALED || r == GL_CONDITION_SATISFIED) break;
    HOST3R_CHECK_MSG(r == GL_TIMEOUT_EXPIRED, "glClientWaitSync failed (0x{:x})", r);
  }
  reset();
}

void GlFence::reset() {
  if (sync_ != nullptr) glDeleteSync(sync_);
  sync_ = nullptr;
}

namespace {

GlObject compile(GLenum type, std::string_view source, std::string_view label) {
  GlObject shader = GlObject::shader(type);
  const char* text = source.data();
  const GLint length = static_cast<GLint>(source.size());
  glShaderSource(shader.id(), 1, &text, &length);
  glCompileShader(shader.id());
  GLint ok = 0;
  glGetShaderiv(shader.id(), GL_COMPILE_STATUS, &ok);
  if (!ok) {
    GLint log_length = 0;
    glGetShaderiv(shader.id(), GL_INFO_LOG_LENGTH, &log_length);
    std::string log(static_cast<size_t>(std::max(log_length, 1)), '\0');
    glGetShaderInfoLog(shader.id(), log_length, nullptr, log.data());
    HOST3R_CHECK_MSG(false, "{} {} shader failed to compile:\n{}\n--- source ---\n{}", label,
                     type == GL_VERTEX_SHADER ? "vertex" : "fragment", log, source);
  }
  return shader;
}

}  // namespace

GlObject link_program(std::string_view vertex_source, std::string_view fragment_source, std::string_view label) {
  GlObject vs = compile(GL_VERTEX_SHADER, vertex_source, label);
  GlObject fs = compile(GL_FRAGMENT_SHADER, fragment_source, label);
  GlObject program(GlKind::kProgram);
  glAttachShader(program.id(), vs.id());
  glAttachShader(program.id(), fs.id());
  glLinkProgram(program.id());
  GLint ok = 0;
  glGetProgramiv(program.id(), GL_LINK_STATUS, &ok);
  if (!ok) {
    GLint log_length = 0;
    glGetProgramiv(program.id(), GL_INFO_LOG_LENGTH, &log_length);
    std::string log(static_cast<size_t>(std::max(log_length, 1)), '\0');
    glGetProgramInfoLog(program.id(), log_length, nullptr, log.data());
    HOST3R_CHECK_MSG(false, "{} program failed to link:\n{}", label, log);
  }
  glDetachShader(program.id(), vs.id());
  glDetachShader(program.id(), fs.id());
  return program;
}

void check_gl(const char* what) {
  const GLenum e = glGetError();
  HOST3R_CHECK_MSG(e == GL_NO_ERROR, "OpenGL error 0x{:04x} after {}", e, what);
}

}  // namespace host3r::render
