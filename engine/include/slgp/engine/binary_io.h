// Binary file plumbing shared by every versioned format (datasets, checkpoints):
// an atomic writer (temporary file, fsync, rename, so an interrupted write
// never leaves a partial file under the final name), a bounds-checked reader
// whose errors name the file and what was expected, and a 64-bit checksum.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <span>
#include <string>
#include <type_traits>
#include <vector>

namespace slgp {

// XXH3-64 of a byte range (libxxhash).
uint64_t checksum64(const void* data, size_t size, uint64_t seed = 0);

// The same checksum computed over pieces fed in order (equal to checksum64 of
// their concatenation), so writers need not assemble the file in memory.
class StreamingChecksum {
 public:
  StreamingChecksum();
  ~StreamingChecksum();
  StreamingChecksum(const StreamingChecksum&) = delete;
  StreamingChecksum& operator=(const StreamingChecksum&) = delete;
  void update(const void* data, size_t size);
  uint64_t digest() const;

 private:
  void* state_;  // XXH3_state_t, kept opaque so xxhash.h stays private
};

// Streams bytes into PATH.tmp.PID and publishes them atomically on commit()
// (flush, fsync, rename). If commit() is never called (an exception, an
// interrupt), the final path is untouched and the destructor removes the
// temporary file. Parent folders are created as needed.
class AtomicFileWriter {
 public:
  explicit AtomicFileWriter(std::string path);
  ~AtomicFileWriter();
  AtomicFileWriter(const AtomicFileWriter&) = delete;
  AtomicFileWriter& operator=(const AtomicFileWriter&) = delete;

  void write_bytes(const void* data, size_t size);
  template <typename T>
  void write(const T& value) {
    static_assert(std::is_trivially_copyable_v<T>);
    write_bytes(&value, sizeof(T));
  }
  template <typename T>
  void write_span(std::span<const T> values) {
    static_assert(std::is_trivially_copyable_v<T>);
    write_bytes(values.data(), values.size_bytes());
  }
  void commit();
  const std::string& path() const { return path_; }

 private:
  std::string path_;
  std::string temp_path_;
  int fd_ = -1;
  bool committed_ = false;
  std::vector<uint8_t> buffer_;
  void flush();
};

// Reads a whole file into memory and hands out checked slices.
class BinaryReader {
 public:
  // `what` names the kind of file in error messages ("dataset", "checkpoint").
  BinaryReader(const std::string& path, std::string what);

  size_t size() const { return bytes_.size(); }
  size_t position() const { return position_; }
  size_t remaining() const { return bytes_.size() - position_; }
  const uint8_t* data() const { return bytes_.data(); }
  const std::string& path() const { return path_; }

  void read_bytes(void* out, size_t size);
  template <typename T>
  T read() {
    static_assert(std::is_trivially_copyable_v<T>);
    T value;
    read_bytes(&value, sizeof(T));
    return value;
  }
  template <typename T>
  void read_vector(std::vector<T>& out, size_t count) {
    static_assert(std::is_trivially_copyable_v<T>);
    require(count * sizeof(T), "array data");
    out.resize(count);
    read_bytes(out.data(), count * sizeof(T));
  }
  // Throws a clear "truncated" error unless `size` more bytes are available.
  void require(size_t size, const std::string& field) const;
  [[noreturn]] void fail(const std::string& problem) const;

 private:
  std::string path_;
  std::string what_;
  std::vector<uint8_t> bytes_;
  size_t position_ = 0;
};

}  // namespace slgp
