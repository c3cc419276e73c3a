// JSON and text file helpers of the reproduction pipeline.
#include "json_files.h"

#include <fstream>
#include <sstream>

#include <fmt/format.h>

#include "slgp/engine/binary_io.h"
#include "slgp/engine/error.h"

namespace slgp::app::reproduce {

nlohmann::ordered_json read_json_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(fmt::format("cannot read {}: it does not exist or is not readable", path));
  std::stringstream text;
  text << in.rdbuf();
  try {
    return nlohmann::ordered_json::parse(text.str());
  } catch (const nlohmann::json::exception& e) {
    throw Error(fmt::format("{} is not valid JSON ({}); delete it and re-run the phase that writes it", path,
                            e.what()));
  }
}

void write_text_file(const std::string& path, const std::string& text) {
  AtomicFileWriter out(path);
  out.write_bytes(text.data(), text.size());
  out.commit();
}

}  // namespace slgp::app::reproduce
