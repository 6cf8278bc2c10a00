#include "core/util/fs.h"

#include <fcntl.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <fstream>

#include "core/util/check.h"

namespace host3r::core {

std::vector<uint8_t> read_file_bytes(const fs::path& path) {
  // A folder opens as a stream on Linux and reports a nonsense size: refuse it by name first.
  std::error_code ec;
  if (fs::is_directory(path, ec)) throw_input_error("{}: is a folder, expected a file", path.string());
  std::ifstream in(path, std::ios::binary);
  if (!in) throw_input_error("{}: cannot open for reading ({})", path.string(), std::strerror(errno));
  in.seekg(0, std::ios::end);
  const std::streamoff size = in.tellg();
  if (size < 0) throw_input_error("{}: cannot tell the file's size (not a regular file?)", path.string());
  in.seekg(0, std::ios::beg);
  std::vector<uint8_t> bytes(static_cast<size_t>(std::max<std::streamoff>(size, 0)));
  if (!bytes.empty() && !in.read(reinterpret_cast<char*>(bytes.data()), size)) {
    throw_input_error("{}: read failed after {} of {} bytes", path.string(), in.gcount(), size);
  }
  return bytes;
}

std::string read_file_text(const fs::path& path) {
  const auto bytes = read_file_bytes(path);
  return std::string(bytes.begin(), bytes.end());
}

fs::path temp_path_beside(const fs::path& path) {
  static std::atomic<uint64_t> counter{0};
  return path.string() + ".tmp." + std::to_string(getpid()) + "." + std::to_string(counter++);
}

void ensure_directory(const fs::path& dir) {
  if (dir.empty()) return;
  if (fs::exists(dir) && !fs::is_directory(dir)) {
    throw_input_error("{}: cannot create folder (a file is in the way)", dir.string());
  }
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (!fs::is_directory(dir)) {
    throw_input_error("{}: cannot create folder ({})", dir.string(), ec ? ec.message() : "unknown error");
  }
}

void require_exists(const fs::path& path, std::string_view what) {
  if (!fs::exists(path)) throw_input_error("{} '{}' does not exist", what, path.string());
}

namespace {
// fsync of a file or folder by path; false when it cannot be opened or synced.
bool fsync_path(const fs::path& path, int flags) {
  const int fd = ::open(path.c_str(), flags | O_CLOEXEC);
  if (fd < 0) return false;
  const bool ok = ::fsync(fd) == 0;
  ::close(fd);
  return ok;
}

// Renames over the target, then syncs the folder so the new name survives a power cut (a
// folder that cannot be synced, e.g. on a file system without directory fsync, is left as is:
// the rename itself is still atomic).
void rename_over(const fs::path& from, const fs::path& to) {
  std::error_code ec;
  fs::rename(from, to, ec);
  if (ec) {
    fs::remove(from, ec);
    throw_input_error("{}: cannot move the written file into place ({})", to.string(), ec.message());
  }
  const fs::path dir = to.parent_path().empty() ? fs::path(".") : to.parent_path();
  fsync_path(dir, O_RDONLY | O_DIRECTORY);
}
}  // namespace

void write_file_atomic(const fs::path& path, std::span<const uint8_t> bytes) {
  ensure_directory(path.parent_path());
  const fs::path tmp = temp_path_beside(path);
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) throw_input_error("{}: cannot create ({})", tmp.string(), std::strerror(errno));
  size_t written = 0;
  while (written < bytes.size()) {
    const ssize_t n = ::write(fd, bytes.data() + written, bytes.size() - written);
    if (n < 0) {
      if (errno == EINTR) continue;
      const int err = errno;
      ::close(fd);
      ::unlink(tmp.c_str());
      throw_input_error("{}: write failed ({})", path.string(), std::strerror(err));
    }
    written += static_cast<size_t>(n);
  }
  if (::fsync(fd) != 0 || ::close(fd) != 0) {
    const int err = errno;
    ::unlink(tmp.c_str());
    throw_input_error("{}: flush failed ({})", path.string(), std::strerror(err));
  }
  rename_over(tmp, path);
}

void write_file_atomic(const fs::path& path, std::string_view text) {
  write_file_atomic(path, std::span<const uint8_t>(reinterpret_cast<const uint8_t*>(text.data()), text.size()));
}

void write_atomic_via(const fs::path& path, const std::function<void(const fs::path&)>& write) {
  ensure_directory(path.parent_path());
  const fs::path tmp = temp_path_beside(path);
  try {
    write(tmp);
  } catch (...) {
    std::error_code ec;
    fs::remove(tmp, ec);
    throw;
  }
  if (!fs::exists(tmp)) throw_input_error("{}: the writer produced no file", path.string());
  // Writers given a path (HDF5, OpenImageIO, ...) close without fsync: the data reaches the disk
  // before the rename makes it visible.
  if (fs::is_regular_file(tmp) && !fsync_path(tmp, O_RDONLY)) {
    const int err = errno;
    std::error_code ec;
    fs::remove(tmp, ec);
    throw_input_error("{}: flush failed ({})", path.string(), std::strerror(err));
  }
  rename_over(tmp, path);
}

}  // namespace host3r::core
