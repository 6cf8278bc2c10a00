#pragma once
// File helpers. Every file the project writes goes through an atomic write: the bytes go to
// "<path>.tmp.<pid>.<n>" in the same folder, are flushed to disk, and the temp file is renamed
// over <path>, so a crash never leaves a half-written file under the final name.
#include <cstdint>
#include <filesystem>
#include <functional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace host3r::core {

namespace fs = std::filesystem;

// Reads a whole file; throws InputError naming the path if it cannot be read.
std::vector<uint8_t> read_file_bytes(const fs::path& path);
std::string read_file_text(const fs::path& path);

// Atomic writes (temp + fsync + rename). Parent folders are created.
void write_file_atomic(const fs::path& path, std::span<const uint8_t> bytes);
void write_file_atomic(const fs::path& path, std::string_view text);

// For writers that need a file name (libraries that open the file themselves, e.g. HDF5,
// OpenEXR): calls write(temp_path), then renames temp_path over path. If write throws, the
// temp file is removed and the exception propagates; path is untouched.
void write_atomic_via(const fs::path& path, const std::function<void(const fs::path&)>& write);

// A unique temp path beside `path` (same folder, so rename is atomic).
fs::path temp_path_beside(const fs::path& path);

// Creates the folder (and parents); throws InputError naming it on failure or if a file is in the way.
void ensure_directory(const fs::path& dir);

// Throws InputError "<what> '<path>' does not exist" unless path exists.
void require_exists(const fs::path& path, std::string_view what);

}  // namespace host3r::core
