#include "core/io/json.h"

#include "core/util/check.h"
#include "core/util/fs.h"

#include <string>

namespace host3r::core {

namespace {
struct TooDeep {
  int depth;
};
}  // namespace

nlohmann::json parse_json(std::string_view text, std::string_view source, int max_depth,
                          const JsonParseCallback& callback) {
  HOST3R_CHECK(max_depth >= 1);
  const auto bounded = [&](int depth, nlohmann::json::parse_event_t event, nlohmann::json& value) {
    if ((event == nlohmann::json::parse_event_t::object_start || event == nlohmann::json::parse_event_t::array_start) &&
        depth >= max_depth)
      throw TooDeep{depth + 1};
    return callback ? callback(depth, event, value) : true;
  };
  try {
    return nlohmann::json::parse(text.begin(), text.end(), bounded);
  } catch (const TooDeep& e) {
    throw_input_error("{}: not valid JSON (nested deeper than {} levels)", source, max_depth);
  } catch (const nlohmann::json::exception& e) {
    throw_input_error("{}: not valid JSON ({})", source, e.what());
  }
}

nlohmann::json read_json_file(const std::filesystem::path& path, int max_depth) {
  return parse_json(read_file_text(path), path.string(), max_depth);
}

}  // namespace host3r::core
