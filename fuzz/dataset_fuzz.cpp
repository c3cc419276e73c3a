// Fuzz target: the dataset reader (data::load_dataset) and what `slgp data
// info` does with the dataset it returns (summarize, JSON).
//
// Input: one mode byte, then the file's bytes. Mode & 3:
//   0  the bytes as they are (magic, version, size and checksum checks);
//   1  the trailing checksum recomputed (reaches the header's field checks);
//   2  the transition count set from the size and the checksum recomputed
//      (reaches the arrays and the statistics on them);
//   3  as 2, with the magic, version and dimensions set too.
#include <cstdint>
#include <vector>

#include "fuzz_util.h"
#include "slgp/data/dataset.h"
#include "slgp/data/dataset_info.h"

namespace {

using namespace slgp;

constexpr size_t kHeaderBytes = 104;  // version 2: 64 bytes of version 1, the map hash and a 32-byte name
constexpr size_t kBytesPerTransition = 4 * (4 + 2 + 4) + 1 + 1 + 4;
constexpr size_t kCountOffset = 20;

void repair(std::vector<uint8_t>& file, int mode) {
  if (mode == 0 || file.size() < kHeaderBytes + sizeof(uint64_t)) return;
  if (mode >= 2) {
    const uint64_t count = (file.size() - kHeaderBytes - sizeof(uint64_t)) / kBytesPerTransition;
    file.resize(kHeaderBytes + count * kBytesPerTransition + sizeof(uint64_t));
    fuzz::store_le<uint64_t>(file, kCountOffset, count);
  }
  if (mode == 3) {
    std::memcpy(file.data(), data::kDatasetMagic, 8);
    fuzz::store_le<uint32_t>(file, 8, data::kDatasetVersion);
    fuzz::store_le<uint32_t>(file, 12, 4);
    fuzz::store_le<uint32_t>(file, 16, 2);
  }
  const size_t body = file.size() - sizeof(uint64_t);
  fuzz::store_le<uint64_t>(file, body, checksum64(file.data(), body));
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* input, size_t size) {
  if (size == 0) return 0;
  static fuzz::MemoryFile file;
  const int mode = input[0] & 3;
  std::vector<uint8_t> bytes(input + 1, input + size);
  repair(bytes, mode);
  const std::string& path = file.write(bytes);

  fuzz::expect_only_product_errors([&] {
    const data::Dataset d = data::load_dataset(path);
    // What the reader promises about a dataset it accepts.
    const auto count = static_cast<size_t>(d.size());
    fuzz::require(d.state.size() == 4 * count && d.next_state.size() == 4 * count && d.action.size() == 2 * count &&
                      d.collision.size() == count && d.episode.size() == count,
                  "every array of a loaded dataset has the transition count's length");
    fuzz::require(d.train_count >= 0 && d.train_count <= d.size(), "train count within [0, count]");
    // `slgp data info FILE [--json]`.
    const data::DatasetInfo info = data::summarize(d);
    (void)data::to_json(info, d.config).dump();
    (void)data::provenance(d).dump();
    (void)data::view(d);
  });
  return 0;
}
