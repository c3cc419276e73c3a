// Writes the seed corpus of the fuzz targets (fuzz/corpus/TARGET/) with the
// product's own writers: small datasets from data::collect, tiny untrained
// models of each checkpoint kind, the bundled threshold files, a few
// instructions, small animated GIFs from render::GifWriter and explorer
// session files from write_session_file (the map seeds are written by hand). Each seed is in its target's input format (a mode byte first
// for the binary readers; see the targets' top comments).
//   build-fuzz/fuzz_make_corpus fuzz/corpus
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include <unistd.h>

#include <nlohmann/json.hpp>

#include "explorer/session_file.h"
#include "slgp/data/collect.h"
#include "slgp/data/dataset.h"
#include "slgp/engine/language/aligner.h"
#include "slgp/engine/language/corpus.h"
#include "slgp/engine/language/lexicon.h"
#include "slgp/engine/models/action_decoder.h"
#include "slgp/engine/models/safety_classifier.h"
#include "slgp/engine/models/world_model.h"
#include "slgp/engine/maze.h"
#include "slgp/engine/rng.h"
#include "slgp/render/gif.h"
#include "slgp/render/image.h"

namespace fs = std::filesystem;
using namespace slgp;

namespace {

std::vector<uint8_t> read_bytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void write_seed(const fs::path& path, const std::vector<uint8_t>& bytes, int mode = -1) {
  std::ofstream out(path, std::ios::binary);
  if (mode >= 0) out.put(static_cast<char>(mode));
  out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  std::printf("%s (%zu bytes)\n", path.c_str(), bytes.size() + (mode >= 0 ? 1 : 0));
}

void write_text(const fs::path& path, const std::string& text) {
  write_seed(path, std::vector<uint8_t>(text.begin(), text.end()));
}

void make_datasets(const fs::path& dir, const fs::path& scratch) {
  fs::create_directories(dir);
  for (const int64_t transitions : {1, 12, 40}) {
    const data::Dataset d = data::collect({.transitions = transitions, .seed = 7, .episode_length = 6});
    const fs::path file = scratch / "dataset.bin";
    data::save_dataset(file, d);
    const std::vector<uint8_t> bytes = read_bytes(file);
    const std::string name = "collect-" + std::to_string(transitions);
    write_seed(dir / (name + "-raw"), bytes, 0);
    write_seed(dir / (name + "-repaired"), bytes, 3);
  }
}

// Mode byte: reader in the low bits, 0x80 = repair the header, 0x40 = the
// file's parts (metadata JSON, a 0 byte, the tensor section; checkpoint_fuzz.cpp).
void write_checkpoint_seeds(const fs::path& dir, const std::string& name, const fs::path& file, int reader) {
  const std::vector<uint8_t> bytes = read_bytes(file);
  write_seed(dir / (name + "-raw"), bytes, reader);
  write_seed(dir / (name + "-repaired"), bytes, reader | 0x80);
  // Payload: u32 kind length, kind, u64 metadata length, metadata, tensor section.
  constexpr size_t kHeaderBytes = 28;
  uint32_t kind_bytes;
  uint64_t metadata_bytes;
  std::memcpy(&kind_bytes, bytes.data() + kHeaderBytes, sizeof kind_bytes);
  const size_t metadata_at = kHeaderBytes + sizeof kind_bytes + kind_bytes + sizeof metadata_bytes;
  std::memcpy(&metadata_bytes, bytes.data() + metadata_at - sizeof metadata_bytes, sizeof metadata_bytes);
  std::vector<uint8_t> parts(bytes.begin() + static_cast<std::ptrdiff_t>(metadata_at),
                             bytes.begin() + static_cast<std::ptrdiff_t>(metadata_at + metadata_bytes));
  parts.push_back(0);
  parts.insert(parts.end(), bytes.begin() + static_cast<std::ptrdiff_t>(metadata_at + metadata_bytes), bytes.end());
  write_seed(dir / (name + "-parts"), parts, reader | 0x40);
}

void make_checkpoints(const fs::path& dir, const fs::path& scratch) {
  fs::create_directories(dir);
  Rng rng(11);
  const models::Normalizer norm{nn::Matrix::Zero(4, 1), nn::Matrix::Ones(4, 1)};
  const fs::path file = scratch / "model.ckpt";

  models::WorldModel world_model({.hidden = 4, .latent = 2, .dropout = 0.0f});
  world_model.init(rng);
  world_model.save_file(file, nlohmann::json::object());
  write_checkpoint_seeds(dir, "world_model", file, 0);

  models::StateLatentNetwork classifier_net(2, 4, 1, norm);
  classifier_net.net().init(rng);
  models::SafetyClassifier(classifier_net).save_file(file, nlohmann::json::object());
  write_checkpoint_seeds(dir, "safety_classifier", file, 1);

  models::StateLatentNetwork decoder_net(2, 4, 2, norm);
  decoder_net.net().init(rng);
  models::ActionDecoder(decoder_net).save_file(file, nlohmann::json::object());
  write_checkpoint_seeds(dir, "action_decoder", file, 2);

  const fs::path language = fs::path(SLGP_SOURCE_DIR) / "assets/language";
  const language::Lexicon lexicon = language::Lexicon::load_file(language / "lexicon.json");
  const language::Corpus corpus = language::load_corpus(language);
  // Prototypes on the bundled map: each route's door centres, wall by wall.
  const maze::Maze& maze = maze::bundled_colordoor();
  nn::Matrix centroids(maze.wall_count(), maze.route_count());
  for (int r = 0; r < maze.route_count(); ++r) {
    const std::vector<int> slots = maze.route_slots(r);
    for (int w = 0; w < maze.wall_count(); ++w) centroids(w, r) = maze.door(w, slots[static_cast<size_t>(w)]).x_center();
  }
  language::Aligner aligner({.dimension = 16}, lexicon, {.hidden = 4, .hidden_layers = 1}, centroids, maze);
  aligner.init(rng);
  aligner.save_file(file, nlohmann::json::object());
  write_checkpoint_seeds(dir, "aligner", file, 3);
  const nlohmann::json extra = {{"corpus", {{"templates", corpus.templates_text}, {"vocabulary", corpus.vocabulary_json}}}};
  aligner.save_file(file, extra);
  write_checkpoint_seeds(dir, "aligner-with-corpus", file, 3);
}

void make_instructions(const fs::path& dir) {
  fs::create_directories(dir);
  const std::vector<std::pair<std::string, std::string>> seeds = {
      {"two-doors", "go through the red door then the green door"},
      {"ordinal", "Take the second door: blue, after the first one, green."},
      {"one-door", "go through the blue door"},
      {"typo", "go thruogh the gren door and then the rde door"},
      {"phrase", "first the green door, after that the blue door"},
      {"unknown-color", "go through the purple door"},
      {"negation", "avoid the red door"},
      {"three-doors", "red then green then blue door"},
      {"no-door", "walk to the goal"},
      {"colorless", "go through the red door and the other door"},
      {"gibberish", "asdf qwer zxcv"},
      {"unicode", "go through the r\xC3\xA9" "d door \xE2\x80\x94 then the green door \xE2\x80\x99"},
      {"full-width", "\xEF\xBC\xA7o through the blue door\xE3\x80\x82then the red door"},
      {"invalid-utf8", "go through the \xC0\xAF red door \xED\xA0\x80"},
      {"control", "go through the red\x01 door\tthen the green\r\n door"},
      {"empty", ""},
  };
  for (const auto& [name, text] : seeds) write_text(dir / name, text);
  // Past the limits (TextLimits: 1000 bytes, 100 words), which mutations reach only slowly.
  std::string words;
  for (int i = 0; i < 101; ++i) words += "red ";
  write_text(dir / "too-many-words", words);
  write_text(dir / "too-long", std::string(1001, 'a'));
}

void make_thresholds(const fs::path& dir) {
  fs::create_directories(dir);
  const fs::path calib = fs::path(SLGP_SOURCE_DIR) / "assets/models/calib";
  write_seed(dir / "bundled", read_bytes(calib / "threshold.json"));
  write_seed(dir / "bundled-paper", read_bytes(calib / "paper/threshold.json"));
  write_text(dir / "with-models",
             R"({"version": 2, "threshold": 0.25, "certified": true, "method": "slgp", "models": )"
             R"({"world_model": "xxh3:0123456789abcdef", "action_decoder": "xxh3:fedcba9876543210", )"
             R"("classifier": "xxh3:00000000deadbeef"}})");
  write_text(dir / "minimal", R"({"threshold": 1})");
}

void fill_rect(render::Image& image, int x0, int y0, int width, int height, render::Rgba color) {
  for (int y = y0; y < y0 + height; ++y) {
    for (int x = x0; x < x0 + width; ++x) image.set(x, y, color);
  }
}

// A figure-like frame: white, an axis, a wall with a coloured door, a marker at `step`.
render::Image figure_frame(int width, int height, int step) {
  render::Image image(width, height, render::Rgba::hex(0xFFFFFF));
  fill_rect(image, 1, height - 2, width - 2, 1, render::Rgba::hex(0x222222));
  fill_rect(image, 1, height / 2, width - 2, 1, render::Rgba::hex(0x7F7F7F));
  fill_rect(image, width / 3, height / 2, 3, 1, render::Rgba::hex(0xD62728));
  fill_rect(image, 2 + (step * 3) % (width - 6), 2 + step % (height / 2 - 3), 2, 2, render::Rgba::hex(0x1F77B4));
  return image;
}

void write_gif_seed(const fs::path& seed, const fs::path& scratch, const std::vector<render::Image>& frames,
                    const render::GifOptions& options) {
  const fs::path file = scratch / "animation.gif";
  std::vector<const render::Image*> palette;
  for (const render::Image& frame : frames) palette.push_back(&frame);
  render::GifWriter writer(file.string(), frames.front().width, frames.front().height, palette, options);
  for (const render::Image& frame : frames) writer.add_frame(frame);
  writer.finish();
  write_seed(seed, read_bytes(file));
}

void make_gifs(const fs::path& dir, const fs::path& scratch) {
  fs::create_directories(dir);
  write_gif_seed(dir / "one-frame", scratch, {figure_frame(16, 12, 0)}, {});
  // Moving marker: every frame after the first is its delta rectangle; frame 4 repeats frame 3
  // (a 1x1 transparent frame). Delay 7 cs, played 3 + 1 times.
  std::vector<render::Image> moving;
  for (const int step : {0, 1, 2, 3, 3, 5}) moving.push_back(figure_frame(32, 24, step));
  write_gif_seed(dir / "delta-frames", scratch, moving, {.delay_cs = 7, .loop_count = 3});
  // Exactly 256 colours (all kept exactly: an 8-bit colour map), then a frame changing one corner.
  render::Image colours(16, 16);
  for (int y = 0; y < 16; ++y) {
    for (int x = 0; x < 16; ++x) {
      colours.set(x, y, {static_cast<uint8_t>(16 * x), static_cast<uint8_t>(16 * y), static_cast<uint8_t>(x ^ y), 255});
    }
  }
  render::Image changed = colours;
  fill_rect(changed, 12, 12, 4, 4, colours.at(0, 0));
  write_gif_seed(dir / "palette-256", scratch, {colours, changed}, {.delay_cs = 100});
}

// Snapshot on the bundled ColorDoor maze, from the start region's centre, with `actions` stepped
// by the simulator.
explorer::SessionSnapshot session(const std::string& instruction, const std::vector<maze::Action>& actions) {
  const maze::Maze& maze = maze::bundled_colordoor();
  explorer::SessionSnapshot s;
  s.map_name = maze.name();
  s.map_hash = maze.hash();
  s.method = "slgp";
  s.params = {{"samples", "300"}, {"elites", "30"}, {"horizon", "40"}, {"alpha", "0.1"},
              {"tau", "0.8"},     {"elite_mode", "hybrid"}, {"warm_start", "true"}};
  s.instruction = instruction;
  s.start = {maze.start().x_center(), maze.start().y_center(), 0, 0};
  s.goal_x = maze.goal().x_center();
  s.goal_y = maze.goal().y_center();
  s.seed = 7;
  maze::State state = s.start;
  for (size_t k = 0; k < actions.size(); ++k) {
    state = maze.step(state, actions[k]).next;
    s.steps.push_back({state, actions[k], 0.5 + 0.01 * static_cast<double>(k), 0.9f, k % 4 == 3});
  }
  return s;
}

void write_session_seed(const fs::path& seed, const fs::path& scratch, const explorer::SessionSnapshot& s) {
  const fs::path file = scratch / "session.json";
  explorer::write_session_file(file.string(), s);
  write_seed(seed, read_bytes(file));
}

void make_sessions(const fs::path& dir, const fs::path& scratch) {
  fs::create_directories(dir);
  write_session_seed(dir / "no-steps", scratch, session("", {}));
  std::vector<maze::Action> climbing;
  for (int k = 0; k < 12; ++k) climbing.push_back({0.8f * std::sin(0.7f * static_cast<float>(k)), 1.0f});
  write_session_seed(dir / "steps", scratch, session("go through the red door then the green door", climbing));
  write_session_seed(dir / "unicode-instruction", scratch,
                     session("passe par la porte \xC2\xAB rouge \xC2\xBB \xE2\x80\x94 puis la verte \xE2\x9C\x93",
                             {{0.5f, 1.0f}, {-2.0f, 0.25f}, {0.0f, -1.0f}}));
  // Into the left wall: the simulator's collision resolution holds x and zeroes vx.
  write_session_seed(dir / "collision", scratch, session("", std::vector<maze::Action>(30, {-1.0f, 0.1f})));
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s CORPUS_DIR\n", argv[0]);
    return 2;
  }
  const fs::path out = argv[1];
  const fs::path scratch = fs::temp_directory_path() / ("slgp-fuzz-corpus-" + std::to_string(::getpid()));
  fs::create_directories(scratch);
  try {
    make_datasets(out / "dataset", scratch);
    make_checkpoints(out / "checkpoint", scratch);
    make_instructions(out / "instruction");
    make_thresholds(out / "threshold");
    make_gifs(out / "gif", scratch);
    make_sessions(out / "session", scratch);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "make_corpus: %s\n", e.what());
    fs::remove_all(scratch);
    return 1;
  }
  fs::remove_all(scratch);
  return 0;
}
