// Checkpoint file writer and verifying reader (format in checkpoint.h). The
// payload is assembled in memory so its checksum can go in the header.
#include "slgp/engine/nn/checkpoint.h"

#include <algorithm>
#include <bit>
#include <cstring>
#include <stdexcept>

#include <fmt/format.h>

#include "slgp/engine/binary_io.h"
#include "slgp/engine/error.h"

namespace slgp::nn {
namespace {

static_assert(std::endian::native == std::endian::little, "checkpoints are stored little-endian");

constexpr size_t kHeaderBytes = sizeof(kCheckpointMagic) + sizeof(uint32_t) + 2 * sizeof(uint64_t);
constexpr uint32_t kMaxNameBytes = 4096;
constexpr int64_t kMaxDimension = int64_t{1} << 31;

// "retrain it[QUALIFIER] (e.g. re-run `COMMAND`)".
std::string make_retrain_hint(const std::string& retrain_command, const std::string& qualifier = "") {
  if (retrain_command.empty()) return "retrain it" + qualifier;
  return fmt::format("retrain it{} (e.g. re-run `{}`)", qualifier, retrain_command);
}

std::string shape_text(Eigen::Index rows, Eigen::Index cols) { return fmt::format("({}, {})", rows, cols); }

class PayloadWriter {
 public:
  template <typename T>
  void write(const T& value) {
    static_assert(std::is_trivially_copyable_v<T>);
    write_bytes(&value, sizeof(T));
  }
  void write_bytes(const void* data, size_t size) {
    const auto* bytes = static_cast<const uint8_t*>(data);
    bytes_.insert(bytes_.end(), bytes, bytes + size);
  }
  template <typename Length>
  void write_string(const std::string& text) {
    write(static_cast<Length>(text.size()));
    write_bytes(text.data(), text.size());
  }
  const std::vector<uint8_t>& bytes() const { return bytes_; }

 private:
  std::vector<uint8_t> bytes_;
};

template <typename Length>
std::string read_string(BinaryReader& reader, const std::string& field, size_t max_bytes) {
  const auto size = reader.read<Length>();
  if (size > max_bytes) reader.fail(fmt::format("corrupted: {} claims {} bytes", field, size));
  reader.require(size, field);
  std::string text(size, '\0');
  reader.read_bytes(text.data(), size);
  return text;
}

}  // namespace

void Checkpoint::add(const std::string& name, const Matrix& value) {
  if (contains(name)) throw std::invalid_argument(fmt::format("checkpoint already has a tensor '{}'", name));
  tensors.push_back(NamedTensor{name, value});
}

bool Checkpoint::contains(const std::string& name) const {
  for (const NamedTensor& tensor : tensors) {
    if (tensor.name == name) return true;
  }
  return false;
}

const Matrix& Checkpoint::get(const std::string& name) const {
  for (const NamedTensor& tensor : tensors) {
    if (tensor.name == name) return tensor.value;
  }
  std::string names;
  for (const NamedTensor& tensor : tensors) names += (names.empty() ? "" : ", ") + tensor.name;
  fail(fmt::format("missing tensor '{}' (the file holds {} tensors: {}); it was saved by a different model: {}",
                   name, tensors.size(), names, retrain_hint()));
}

const Matrix& Checkpoint::get(const std::string& name, Eigen::Index rows, Eigen::Index cols) const {
  const Matrix& value = get(name);
  if (value.rows() != rows || value.cols() != cols) {
    fail(fmt::format("shape mismatch: tensor '{}' is {} in the file but the model expects {}; the file was "
                     "trained with a different configuration: use the settings it was trained with, or {}",
                     name, shape_text(value.rows(), value.cols()), shape_text(rows, cols), retrain_hint()));
  }
  return value;
}

std::string Checkpoint::retrain_hint() const { return make_retrain_hint(retrain_command); }

void Checkpoint::fail(const std::string& problem) const {
  const std::string where = source_path.empty() ? "checkpoint" : fmt::format("checkpoint file {}", source_path);
  throw Error(fmt::format("{}: {}", where, problem));
}

void save_checkpoint(const std::string& path, const Checkpoint& checkpoint) {
  PayloadWriter payload;
  payload.write_string<uint32_t>(checkpoint.kind);
  payload.write_string<uint64_t>(checkpoint.metadata.dump());
  payload.write(static_cast<uint32_t>(checkpoint.tensors.size()));
  for (const NamedTensor& tensor : checkpoint.tensors) {
    payload.write_string<uint32_t>(tensor.name);
    payload.write(static_cast<int64_t>(tensor.value.rows()));
    payload.write(static_cast<int64_t>(tensor.value.cols()));
    payload.write_bytes(tensor.value.data(), static_cast<size_t>(tensor.value.size()) * sizeof(float));
  }
  const std::vector<uint8_t>& bytes = payload.bytes();

  AtomicFileWriter writer(path);
  writer.write_bytes(kCheckpointMagic, sizeof(kCheckpointMagic));
  writer.write(kCheckpointVersion);
  writer.write(static_cast<uint64_t>(bytes.size()));
  writer.write(checksum64(bytes.data(), bytes.size()));
  writer.write_bytes(bytes.data(), bytes.size());
  writer.commit();
}

Checkpoint load_checkpoint(const std::string& path, const std::string& expected_kind,
                           const std::string& retrain_command) {
  BinaryReader reader(path, "checkpoint");
  const std::string hint = make_retrain_hint(retrain_command);

  if (reader.size() == 0) {
    reader.fail(fmt::format("the file is empty (an interrupted copy?): copy it again or {}", hint));
  }
  const size_t magic_bytes = std::min(reader.size(), sizeof(kCheckpointMagic));
  if (std::memcmp(reader.data(), kCheckpointMagic, magic_bytes) != 0) {
    reader.fail("not an SLGP checkpoint (it does not start with \"SLGPCKPT\"): check the path");
  }
  if (reader.size() < kHeaderBytes) {
    reader.fail(fmt::format("truncated: the file has {} bytes, fewer than the {}-byte header: copy it again or {}",
                            reader.size(), kHeaderBytes, hint));
  }
  char magic[sizeof(kCheckpointMagic)];  // compared above
  reader.read_bytes(magic, sizeof(magic));
  const auto version = reader.read<uint32_t>();
  if (version < kCheckpointVersion) {
    reader.fail(fmt::format("checkpoint v{} from an older build (this build reads v{}): {}", version,
                            kCheckpointVersion, hint));
  }
  if (version > kCheckpointVersion) {
    reader.fail(fmt::format("checkpoint v{} from a newer build (this build reads v{}): open it with that build, or "
                            "{}",
                            version, kCheckpointVersion, make_retrain_hint(retrain_command, " with this one")));
  }
  const auto payload_bytes = reader.read<uint64_t>();
  const auto stored_checksum = reader.read<uint64_t>();
  if (payload_bytes > reader.remaining()) {
    reader.fail(fmt::format("truncated: the header promises {} bytes of data but only {} follow (an interrupted "
                            "copy?): copy it again or {}",
                            payload_bytes, reader.remaining(), hint));
  }
  if (payload_bytes < reader.remaining()) {
    reader.fail(fmt::format("corrupted: {} unexpected bytes after the data: restore the file or {}",
                            reader.remaining() - payload_bytes, hint));
  }
  const uint64_t actual_checksum = checksum64(reader.data() + reader.position(), payload_bytes);
  if (actual_checksum != stored_checksum) {
    reader.fail(fmt::format("corrupted: checksum mismatch (stored {:016x}, computed {:016x}): restore the file or {}",
                            stored_checksum, actual_checksum, hint));
  }

  Checkpoint checkpoint;
  checkpoint.source_path = path;
  checkpoint.retrain_command = retrain_command;
  checkpoint.kind = read_string<uint32_t>(reader, "kind", kMaxNameBytes);
  if (checkpoint.kind != expected_kind) {
    reader.fail(fmt::format("holds a '{}' checkpoint, not the '{}' checkpoint expected here: check the path",
                            checkpoint.kind, expected_kind));
  }
  const std::string metadata_text = read_string<uint64_t>(reader, "metadata", reader.remaining());
  try {
    checkpoint.metadata = nlohmann::json::parse(metadata_text);
  } catch (const nlohmann::json::exception& error) {
    reader.fail(fmt::format("corrupted metadata ({}): {}", error.what(), hint));
  }
  const auto tensor_count = reader.read<uint32_t>();
  for (uint32_t t = 0; t < tensor_count; ++t) {
    std::string name = read_string<uint32_t>(reader, "tensor name", kMaxNameBytes);
    const auto rows = reader.read<int64_t>();
    const auto cols = reader.read<int64_t>();
    if (rows < 0 || cols < 0 || rows >= kMaxDimension || cols >= kMaxDimension) {
      reader.fail(fmt::format("corrupted: tensor '{}' has shape ({}, {})", name, rows, cols));
    }
    if (checkpoint.contains(name)) reader.fail(fmt::format("corrupted: tensor '{}' appears twice", name));
    const size_t data_bytes = static_cast<size_t>(rows) * static_cast<size_t>(cols) * sizeof(float);
    reader.require(data_bytes, fmt::format("tensor '{}'", name));
    Matrix value(rows, cols);
    if (data_bytes > 0) reader.read_bytes(value.data(), data_bytes);
    checkpoint.tensors.push_back(NamedTensor{std::move(name), std::move(value)});
  }
  if (reader.remaining() != 0) {
    reader.fail(fmt::format("corrupted: {} bytes left after the last tensor: {}", reader.remaining(), hint));
  }
  return checkpoint;
}

}  // namespace slgp::nn
