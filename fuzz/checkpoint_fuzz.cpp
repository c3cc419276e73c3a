// Fuzz target: the checkpoint reader (nn::load_checkpoint) behind the four
// model readers — WorldModel, SafetyClassifier, ActionDecoder and Aligner
// ::load_file — and one use of each loaded model, as the planner and
// `slgp match` / `evaluate --per-route` would use it.
//
// Input: one mode byte, then the file's bytes. Mode & 3 picks the reader;
// with mode & 0x80 the header is repaired (magic, version, payload size and
// checksum recomputed), so mutations reach the payload: the kind, the
// metadata JSON, the tensors and the model configurations. With mode & 0x40
// the input is not a file but its parts — the metadata JSON text, a 0 byte,
// then the tensor section (u32 count, tensors) — and the file is composed
// around them (header, the reader's kind, the metadata's length), so
// mutations of the JSON that change its length still reach the models'
// configuration readers.
#include <algorithm>
#include <cstdint>
#include <string>
#include <vector>

#include "fuzz_util.h"
#include "slgp/engine/language/aligner.h"
#include "slgp/engine/language/route_episodes.h"
#include "slgp/engine/models/action_decoder.h"
#include "slgp/engine/models/safety_classifier.h"
#include "slgp/engine/models/world_model.h"
#include "slgp/engine/nn/checkpoint.h"

namespace {

using namespace slgp;

constexpr size_t kHeaderBytes = 8 + 4 + 8 + 8;
constexpr int kBatch = 3;

const char* expected_kind(int reader) {
  switch (reader) {
    case 0:
      return models::kWorldModelKind;
    case 1:
      return models::kSafetyClassifierKind;
    case 2:
      return models::kActionDecoderKind;
    default:
      return language::kAlignerKind;
  }
}

// File bytes from [metadata JSON] 0 [tensor section], header left to repair_header.
std::vector<uint8_t> compose(const uint8_t* parts, size_t size, int reader) {
  const auto* end = parts + size;
  const auto* split = std::find(parts, end, uint8_t{0});
  const std::string kind = expected_kind(reader);
  std::vector<uint8_t> file(kHeaderBytes, 0);
  const auto append = [&file](const void* data, size_t n) {
    const auto* bytes = static_cast<const uint8_t*>(data);
    file.insert(file.end(), bytes, bytes + n);
  };
  const auto kind_bytes = static_cast<uint32_t>(kind.size());
  const auto metadata_bytes = static_cast<uint64_t>(split - parts);
  append(&kind_bytes, sizeof kind_bytes);
  append(kind.data(), kind.size());
  append(&metadata_bytes, sizeof metadata_bytes);
  append(parts, static_cast<size_t>(split - parts));
  if (split != end) append(split + 1, static_cast<size_t>(end - split - 1));
  return file;
}

void repair_header(std::vector<uint8_t>& file) {
  if (file.size() < kHeaderBytes) return;
  std::memcpy(file.data(), nn::kCheckpointMagic, 8);
  fuzz::store_le<uint32_t>(file, 8, nn::kCheckpointVersion);
  const size_t payload = file.size() - kHeaderBytes;
  fuzz::store_le<uint64_t>(file, 12, payload);
  fuzz::store_le<uint64_t>(file, 20, checksum64(file.data() + kHeaderBytes, payload));
}

// A few states inside the maze and latent actions for a model of `latent` dimensions.
nn::Matrix states() {
  nn::Matrix s(4, kBatch);
  s << 9.5f, 3.0f, 15.0f, 2.0f, 9.0f, 17.0f, 0.1f, 0.0f, -0.2f, 0.0f, 0.3f, 0.1f;
  return s;
}
nn::Matrix latents(int latent) { return nn::Matrix::Constant(latent, kBatch, 0.5f); }

void use_world_model(const std::string& path) {
  models::WorldModel model = models::WorldModel::load_file(path);
  const nn::Matrix s = states();
  nn::Matrix z(model.latent(), kBatch), s_next(4, kBatch);
  model.encode_mean(z, s, s);
  model.predict_next(s_next, s, z);
}

void use_classifier(const std::string& path) {
  models::SafetyClassifier classifier = models::SafetyClassifier::load_file(path);
  nn::Matrix p(1, kBatch);
  classifier.probability_safe(p, states(), latents(classifier.latent()));
}

void use_action_decoder(const std::string& path) {
  models::ActionDecoder decoder = models::ActionDecoder::load_file(path);
  nn::Matrix a(2, kBatch);
  decoder.act(a, states(), latents(decoder.latent()));
}

void use_aligner(const std::string& path) {
  language::Aligner aligner = language::Aligner::load_file(path);
  const language::Match match = aligner.match("go through the red door then the green door");
  (void)language::to_json(match, aligner.maze()).dump();
  // `evaluate --per-route`: the corpus saved in the checkpoint, realised and matched.
  (void)language::route_episodes(aligner, 1, 0);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* input, size_t size) {
  if (size == 0) return 0;
  static fuzz::MemoryFile file;
  const uint8_t mode = input[0];
  std::vector<uint8_t> bytes = (mode & 0x40) ? compose(input + 1, size - 1, mode & 3)
                                             : std::vector<uint8_t>(input + 1, input + size);
  if (mode & 0xC0) repair_header(bytes);
  const std::string& path = file.write(bytes);

  fuzz::expect_only_product_errors([&] {
    switch (mode & 3) {
      case 0:
        use_world_model(path);
        break;
      case 1:
        use_classifier(path);
        break;
      case 2:
        use_action_decoder(path);
        break;
      default:
        use_aligner(path);
        break;
    }
  });
  return 0;
}
