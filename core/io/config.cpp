#include "core/io/config.h"

namespace host3r::core::config_detail {

YAML::Node load_yaml_text(std::string_view text, const std::string& source) {
  try {
    return YAML::Load(std::string(text));
  } catch (const YAML::Exception& e) {
    throw_input_error("{}:{}:{}: YAML syntax error: {}", source, e.mark.line + 1, e.mark.column + 1, e.msg);
  }
}

YAML::Node load_yaml_file(const fs::path& path) { return load_yaml_text(read_file_text(path), path.string()); }

}  // namespace host3r::core::config_detail
