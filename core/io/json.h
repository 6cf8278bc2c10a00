#pragma once
// JSON from outside (poses and intrinsics files, sidecars, checkpoints' state, safetensors
// headers, logs): one parser entry for the project, so every JSON input is bounded the same way.
// Every failure is an InputError naming the source - a syntax error, a number out of range
// (1e400), or nesting deeper than max_depth: the tree is destroyed (and printed in error
// messages) recursively, so an unbounded depth (a few MB of '[') would overflow the stack.
#include <nlohmann/json.hpp>

#include <filesystem>
#include <functional>
#include <string_view>

namespace host3r::core {

inline constexpr int kMaxJsonDepth = 64;

// An extra per-event check (nlohmann's parser callback: depth, event, value; return false to
// drop the value); it may throw InputError.
using JsonParseCallback = std::function<bool(int depth, nlohmann::json::parse_event_t event, nlohmann::json& value)>;

// Parses `text`; `source` (a path, or "path: what") names it in errors: "SOURCE: not valid JSON (...)".
nlohmann::json parse_json(std::string_view text, std::string_view source, int max_depth = kMaxJsonDepth,
                          const JsonParseCallback& callback = {});
// Reads and parses a file (a missing or unreadable file is an InputError naming it).
nlohmann::json read_json_file(const std::filesystem::path& path, int max_depth = kMaxJsonDepth);

}  // namespace host3r::core
