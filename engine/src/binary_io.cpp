#include "slgp/engine/binary_io.h"

#include <fcntl.h>
#include <signal.h>
#include <unistd.h>
#include <xxhash.h>

#include <cerrno>
#include <filesystem>
#include <fstream>

#include <fmt/format.h>

#include "slgp/engine/error.h"

namespace slgp {
namespace {
constexpr size_t kWriteBufferBytes = 1 << 20;
}

uint64_t checksum64(const void* data, size_t size, uint64_t seed) {
  return XXH3_64bits_withSeed(data, size, seed);
}

StreamingChecksum::StreamingChecksum() : state_(XXH3_createState()) {
  XXH3_64bits_reset_withSeed(static_cast<XXH3_state_t*>(state_), 0);
}
StreamingChecksum::~StreamingChecksum() { XXH3_freeState(static_cast<XXH3_state_t*>(state_)); }
void StreamingChecksum::update(const void* data, size_t size) {
  XXH3_64bits_update(static_cast<XXH3_state_t*>(state_), data, size);
}
uint64_t StreamingChecksum::digest() const { return XXH3_64bits_digest(static_cast<XXH3_state_t*>(state_)); }

namespace {

// Removes PATH.tmp.PID files left by writers that were killed (their PID is no
// longer running), and says so on stderr: nothing else would ever clean them.
void remove_stale_temporaries(const std::string& path) {
  const std::filesystem::path target(path);
  const std::filesystem::path folder = target.parent_path().empty() ? "." : target.parent_path();
  const std::string prefix = target.filename().string() + ".tmp.";
  std::error_code ec;
  for (const auto& entry : std::filesystem::directory_iterator(folder, ec)) {
    const std::string name = entry.path().filename().string();
    if (!name.starts_with(prefix)) continue;
    const std::string digits = name.substr(prefix.size());
    if (digits.empty() || digits.size() > 9 || digits.find_first_not_of("0123456789") != std::string::npos) continue;
    const long pid = std::stol(digits);
    if (pid == static_cast<long>(::getpid()) || ::kill(static_cast<pid_t>(pid), 0) == 0 || errno != ESRCH) continue;
    std::error_code size_error, remove_error;
    const auto bytes = std::filesystem::file_size(entry.path(), size_error);
    if (std::filesystem::remove(entry.path(), remove_error)) {
      fmt::print(stderr, "note: removed {} ({} bytes), left by an interrupted write (process {} is gone)\n",
                 entry.path().string(), size_error ? 0 : bytes, pid);
    }
  }
}

}  // namespace

AtomicFileWriter::AtomicFileWriter(std::string path) : path_(std::move(path)) {
  const std::filesystem::path parent = std::filesystem::path(path_).parent_path();
  if (!parent.empty()) {
    std::error_code ec;
    std::filesystem::create_directories(parent, ec);
    if (ec) throw Error(fmt::format("cannot create folder {}: {}", parent.string(), ec.message()));
  }
  remove_stale_temporaries(path_);
  temp_path_ = fmt::format("{}.tmp.{}", path_, static_cast<long>(::getpid()));
  fd_ = ::open(temp_path_.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd_ < 0) {
    throw Error(fmt::format("cannot write {}: {}", temp_path_, std::strerror(errno)));
  }
  buffer_.reserve(kWriteBufferBytes);
}

AtomicFileWriter::~AtomicFileWriter() {
  if (fd_ >= 0) ::close(fd_);
  if (!committed_) ::unlink(temp_path_.c_str());
}

void AtomicFileWriter::flush() {
  const uint8_t* p = buffer_.data();
  size_t left = buffer_.size();
  while (left > 0) {
    const ssize_t n = ::write(fd_, p, left);
    if (n < 0) {
      if (errno == EINTR) continue;
      throw Error(fmt::format("writing {} failed: {}", temp_path_, std::strerror(errno)));
    }
    p += n;
    left -= static_cast<size_t>(n);
  }
  buffer_.clear();
}

void AtomicFileWriter::write_bytes(const void* data, size_t size) {
  const auto* p = static_cast<const uint8_t*>(data);
  if (size >= kWriteBufferBytes) {
    flush();
    buffer_.assign(p, p + size);
    flush();
    return;
  }
  if (buffer_.size() + size > kWriteBufferBytes) flush();
  buffer_.insert(buffer_.end(), p, p + size);
}

void AtomicFileWriter::commit() {
  flush();
  if (::fsync(fd_) != 0) {
    throw Error(fmt::format("fsync of {} failed: {}", temp_path_, std::strerror(errno)));
  }
  ::close(fd_);
  fd_ = -1;
  if (::rename(temp_path_.c_str(), path_.c_str()) != 0) {
    throw Error(fmt::format("cannot rename {} to {}: {}", temp_path_, path_, std::strerror(errno)));
  }
  committed_ = true;
}

BinaryReader::BinaryReader(const std::string& path, std::string what)
    : path_(path), what_(std::move(what)) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) {
    throw Error(fmt::format("{} file {} does not exist", what_, path));
  }
  if (std::filesystem::is_directory(path, ec)) {
    throw Error(fmt::format("{} path {} is a folder, not a file", what_, path));
  }
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  if (!in) throw Error(fmt::format("cannot open {} file {}", what_, path));
  const std::streamsize size = in.tellg();
  in.seekg(0);
  bytes_.resize(static_cast<size_t>(size));
  if (size > 0 && !in.read(reinterpret_cast<char*>(bytes_.data()), size)) {
    throw Error(fmt::format("cannot read {} file {}", what_, path));
  }
}

void BinaryReader::require(size_t size, const std::string& field) const {
  if (size > remaining()) {
    fail(fmt::format("truncated: {} needs {} more bytes at offset {} but the file ends after {} bytes",
                     field, size, position_, bytes_.size()));
  }
}

void BinaryReader::read_bytes(void* out, size_t size) {
  require(size, "header field");
  if (size > 0) std::memcpy(out, bytes_.data() + position_, size);  // out may be null for an empty array
  position_ += size;
}

void BinaryReader::fail(const std::string& problem) const {
  throw Error(fmt::format("{} file {}: {}", what_, path_, problem));
}

}  // namespace slgp
