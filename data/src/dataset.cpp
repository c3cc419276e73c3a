#include "slgp/data/dataset.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#include <fmt/format.h>

#include "slgp/engine/binary_io.h"
#include "slgp/engine/colordoor.h"
#include "slgp/engine/error.h"
#include "slgp/engine/maze.h"

namespace slgp::data {
namespace {

constexpr uint32_t kStateDim = colordoor::kStateDim;
constexpr uint32_t kActionDim = colordoor::kActionDim;
constexpr size_t kMapNameBytes = 32;
static_assert(kMapNameBytes > maze::kMaxMapNameLength, "the header holds the longest map name and its NUL");
constexpr size_t kHeaderBytesV1 = 8 + 4 * 3 + 8 * 4 + 4 * 3;
constexpr uint32_t kMaxDatasetMaps = 100000;
constexpr size_t kHeaderBytes = kHeaderBytesV1 + 8 + kMapNameBytes;
constexpr size_t kBytesPerTransition =
    sizeof(float) * (2 * kStateDim + kActionDim) + 2 * sizeof(uint8_t) + sizeof(uint32_t);

template <typename T>
std::span<const T> as_span(const std::vector<T>& v) {
  return {v.data(), v.size()};
}

}  // namespace

void Dataset::resize(int64_t count) {
  const auto n = static_cast<size_t>(count);
  state.resize(n * kStateDim);
  action.resize(n * kActionDim);
  next_state.resize(n * kStateDim);
  safe.resize(n);
  collision.resize(n);
  episode.resize(n);
}

void save_dataset(const std::string& path, const Dataset& d) {
  const auto count = static_cast<uint64_t>(d.size());
  std::vector<uint8_t> header;
  header.reserve(kHeaderBytes);
  auto put = [&header](const auto& value) {
    const auto* p = reinterpret_cast<const uint8_t*>(&value);
    header.insert(header.end(), p, p + sizeof(value));
  };
  header.insert(header.end(), kDatasetMagic, kDatasetMagic + 8);
  put(d.many_maps() ? kDatasetVersion : uint32_t{2});  // one map: the version-2 layout, as before
  put(kStateDim);
  put(kActionDim);
  put(count);
  put(static_cast<uint64_t>(d.train_count));
  put(static_cast<uint64_t>(d.episode_count));
  put(d.config.seed);
  put(static_cast<uint32_t>(d.config.episode_length));
  put(d.config.action_correlation);
  put(d.config.action_scale);
  put(d.map.hash);
  auto put_name = [&header](const std::string& text) {
    char name[kMapNameBytes] = {};
    std::memcpy(name, text.data(), std::min(text.size(), kMapNameBytes - 1));
    header.insert(header.end(), name, name + kMapNameBytes);
  };
  put_name(d.map.name);
  if (d.many_maps()) {
    put(static_cast<uint32_t>(d.maps.size()));
    for (const DatasetMap& m : d.maps) {
      put(m.id.hash);
      put_name(m.id.name);
      put(static_cast<uint64_t>(m.train));
      put(static_cast<uint64_t>(m.validation));
      put(static_cast<uint32_t>(m.text.size()));
      header.insert(header.end(), m.text.begin(), m.text.end());
    }
  }

  // Checksum the bytes in file order without building the file in memory.
  StreamingChecksum hash;
  hash.update(header.data(), header.size());
  auto hash_vector = [&hash](const auto& v) { hash.update(v.data(), v.size() * sizeof(v[0])); };
  hash_vector(d.state);
  hash_vector(d.action);
  hash_vector(d.next_state);
  hash_vector(d.safe);
  hash_vector(d.collision);
  hash_vector(d.episode);

  AtomicFileWriter out(path);
  out.write_bytes(header.data(), header.size());
  out.write_span(as_span(d.state));
  out.write_span(as_span(d.action));
  out.write_span(as_span(d.next_state));
  out.write_span(as_span(d.safe));
  out.write_span(as_span(d.collision));
  out.write_span(as_span(d.episode));
  out.write(hash.digest());
  out.commit();
}

Dataset load_dataset(const std::string& path) {
  BinaryReader in(path, "dataset");
  if (in.size() < 8 || std::memcmp(in.data(), kDatasetMagic, 8) != 0) {
    in.fail("not an SLGP dataset (wrong magic bytes); create one with `slgp collect --out FILE`");
  }
  char magic[8];
  in.read_bytes(magic, 8);
  const auto version = in.read<uint32_t>();
  if (version != kDatasetVersion && version != 2 && version != 1) {
    in.fail(fmt::format("format version {} but this build reads version {}: {}", version, kDatasetVersion,
                        version < kDatasetVersion ? "re-collect it with `slgp collect`"
                                                  : "it was written by a newer build of slgp"));
  }
  const auto state_dim = in.read<uint32_t>();
  const auto action_dim = in.read<uint32_t>();
  if (state_dim != kStateDim || action_dim != kActionDim) {
    in.fail(fmt::format("state/action dimensions {}/{} but ColorDoor has {}/{}", state_dim, action_dim,
                        kStateDim, kActionDim));
  }
  Dataset d;
  const auto count = in.read<uint64_t>();
  d.train_count = static_cast<int64_t>(in.read<uint64_t>());
  d.episode_count = static_cast<int64_t>(in.read<uint64_t>());
  d.config.seed = in.read<uint64_t>();
  d.config.episode_length = static_cast<int>(in.read<uint32_t>());
  d.config.action_correlation = in.read<float>();
  d.config.action_scale = in.read<float>();
  d.config.transitions = static_cast<int64_t>(count);
  if (d.train_count < 0 || static_cast<uint64_t>(d.train_count) > count) {
    in.fail(fmt::format("train count {} exceeds the {} transitions", d.train_count, count));
  }
  auto read_name = [&in] {
    char name[kMapNameBytes];
    in.read_bytes(name, kMapNameBytes);
    std::string text(name, strnlen(name, kMapNameBytes));
    if (const auto problem = maze::map_name_problem(text)) {
      in.fail(fmt::format("damaged: the header's map name is not one ({}); re-collect it with `slgp collect`",
                          *problem));
    }
    return text;
  };
  if (version == 1) {
    d.map = bundled_map_id();
  } else {
    d.map.hash = in.read<uint64_t>();
    d.map.name = read_name();
  }
  if (version == 3) {
    const auto maps = in.read<uint32_t>();
    if (maps == 0 || maps > kMaxDatasetMaps) {
      in.fail(fmt::format("damaged: its map table holds {} maps (1 to {} expected)", maps, kMaxDatasetMaps));
    }
    int64_t train = 0, validation = 0;
    for (uint32_t k = 0; k < maps; ++k) {
      DatasetMap m;
      m.id.hash = in.read<uint64_t>();
      m.id.name = read_name();
      m.train = static_cast<int64_t>(in.read<uint64_t>());
      m.validation = static_cast<int64_t>(in.read<uint64_t>());
      const auto bytes = in.read<uint32_t>();
      if (bytes > in.remaining()) in.fail(fmt::format("truncated inside the text of map {}", k));
      m.text.resize(bytes);
      in.read_bytes(m.text.data(), bytes);
      if (checksum64(m.text.data(), m.text.size()) != m.id.hash) {
        in.fail(fmt::format("damaged: the text of map {} ('{}') does not have its recorded hash", k, m.id.name));
      }
      if (m.train < 0 || m.validation < 0 || m.train > static_cast<int64_t>(count) ||
          m.validation > static_cast<int64_t>(count)) {
        in.fail(fmt::format("damaged: map {} claims {} + {} transitions of {}", k, m.train, m.validation, count));
      }
      train += m.train;
      validation += m.validation;
      d.maps.push_back(std::move(m));
    }
    if (train != d.train_count || train + validation != static_cast<int64_t>(count)) {
      in.fail(fmt::format("damaged: its maps hold {} + {} transitions but the header {} + {}", train, validation,
                          d.train_count, static_cast<int64_t>(count) - d.train_count));
    }
    if (map_set_id(d.maps) != d.map) in.fail("damaged: the header's map set does not match its map table");
  }
  const size_t header_bytes = in.position();

  if (count > (in.size() / kBytesPerTransition) + 1) {
    in.fail(fmt::format("truncated: the header promises {} transitions ({} bytes) but the file has {} bytes",
                        count, header_bytes + count * kBytesPerTransition + 8, in.size()));
  }
  const size_t expected = header_bytes + count * kBytesPerTransition + sizeof(uint64_t);
  if (in.size() < expected) {
    in.fail(fmt::format("truncated: expected {} bytes for {} transitions but the file has {}; "
                        "re-collect it with `slgp collect`",
                        expected, count, in.size()));
  }
  if (in.size() > expected) {
    in.fail(fmt::format("{} unexpected bytes after the data (expected {} bytes in all)", in.size() - expected,
                        expected));
  }
  uint64_t stored_checksum;
  std::memcpy(&stored_checksum, in.data() + expected - sizeof(uint64_t), sizeof(uint64_t));
  if (checksum64(in.data(), expected - sizeof(uint64_t)) != stored_checksum) {
    in.fail("checksum mismatch: the file is corrupted; re-collect it with `slgp collect`");
  }
  in.read_vector(d.state, count * kStateDim);
  in.read_vector(d.action, count * kActionDim);
  in.read_vector(d.next_state, count * kStateDim);
  in.read_vector(d.safe, count);
  in.read_vector(d.collision, count);
  in.read_vector(d.episode, count);
  // A valid checksum over non-finite numbers means a writer stored them: no model can train on those.
  for (const std::vector<float>* values : {&d.state, &d.action, &d.next_state}) {
    const auto bad = std::find_if(values->begin(), values->end(), [](float v) { return !std::isfinite(v); });
    if (bad != values->end()) {
      in.fail(fmt::format("transition {} holds a non-finite number ({}); re-collect it with `slgp collect`",
                          (bad - values->begin()) / (values == &d.action ? kActionDim : kStateDim), *bad));
    }
  }
  return d;
}

MapId map_set_id(const std::vector<DatasetMap>& maps) {
  StreamingChecksum hash;
  for (const DatasetMap& m : maps) hash.update(&m.id.hash, sizeof(m.id.hash));
  return {fmt::format("maps-{}", maps.size()), hash.digest()};
}

std::vector<maze::Maze> dataset_mazes(const Dataset& d) {
  std::vector<maze::Maze> mazes;
  mazes.reserve(d.maps.size());
  for (const DatasetMap& m : d.maps) mazes.push_back(maze::Maze::parse(m.text, fmt::format("map '{}' of the dataset", m.id.name)));
  return mazes;
}

models::TransitionView view(const Dataset& d, const maze::Maze& maze) {
  models::TransitionView v = view(d);
  v.maps = {{0, d.size(), &maze}};
  return v;
}

models::TransitionView view(const Dataset& d, const std::vector<maze::Maze>& mazes) {
  if (mazes.size() != d.maps.size()) {
    throw Error(fmt::format("{} maps for a dataset over {}", mazes.size(), d.maps.size()));
  }
  models::TransitionView v = view(d);
  int64_t at = 0;
  for (size_t k = 0; k < mazes.size(); ++k) {
    v.maps.push_back({at, at + d.maps[k].train, &mazes[k]});
    at += d.maps[k].train;
  }
  for (size_t k = 0; k < mazes.size(); ++k) {
    v.maps.push_back({at, at + d.maps[k].validation, &mazes[k]});
    at += d.maps[k].validation;
  }
  return v;
}

models::TransitionView view(const Dataset& d) {
  return {.state = d.state.data(),
          .next_state = d.next_state.data(),
          .action = d.action.data(),
          .safe = d.safe.data(),
          .episode = d.episode.data(),
          .count = d.size(),
          .train_count = d.train_count,
          .maps = {}};
}

MapId bundled_map_id() { return {maze::bundled_colordoor().name(), maze::bundled_colordoor().hash()}; }

std::string describe(const MapId& map) { return fmt::format("'{}' (xxh3:{:016x})", map.name, map.hash); }

nlohmann::json provenance(const Dataset& d) {
  StreamingChecksum hash;
  hash.update(d.state.data(), d.state.size() * sizeof(float));
  hash.update(d.next_state.data(), d.next_state.size() * sizeof(float));
  nlohmann::json p = {{"transitions", d.size()},
          {"train_transitions", d.train_count},
          {"seed", d.config.seed},
          {"episode_length", d.config.episode_length},
          {"action_correlation", d.config.action_correlation},
          {"action_scale", d.config.action_scale},
          {"map", {{"name", d.map.name}, {"hash", fmt::format("xxh3:{:016x}", d.map.hash)}}},
          {"checksum", fmt::format("{:016x}", hash.digest())}};
  if (d.many_maps()) {
    nlohmann::json maps = nlohmann::json::array();
    for (const DatasetMap& m : d.maps) {
      maps.push_back({{"name", m.id.name}, {"hash", fmt::format("xxh3:{:016x}", m.id.hash)}});
    }
    p["maps"] = std::move(maps);
  }
  return p;
}

}  // namespace slgp::data
