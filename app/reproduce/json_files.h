// Reading and writing the pipeline's JSON and text files. Reads fail with a
// slgp::Error naming the file and what to do; writes are atomic.
#pragma once

#include <string>

#include <nlohmann/json.hpp>

namespace slgp::app::reproduce {

nlohmann::ordered_json read_json_file(const std::string& path);
// Writes text atomically (temporary file, then rename).
void write_text_file(const std::string& path, const std::string& text);

}  // namespace slgp::app::reproduce
