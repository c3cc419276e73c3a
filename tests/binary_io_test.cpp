#include "slgp/engine/binary_io.h"

#include <filesystem>
#include <fstream>
#include <stdexcept>

#include <gtest/gtest.h>

#include "slgp/engine/error.h"
#include "test_util.h"

namespace slgp {
namespace {

std::string read_all(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}

TEST(AtomicFileWriter, CommitPublishesTheBytes) {
  test::TempDir dir;
  const std::string path = dir.file("sub/folder/out.bin");
  {
    AtomicFileWriter out(path);
    out.write<uint32_t>(0x01020304u);
    out.write_bytes("abc", 3);
    EXPECT_FALSE(std::filesystem::exists(path));
    out.commit();
  }
  const std::string bytes = read_all(path);
  ASSERT_EQ(bytes.size(), 7u);
  EXPECT_EQ(bytes.substr(4), "abc");
}

TEST(AtomicFileWriter, AbandonedWriteKeepsThePreviousFileAndLeavesNoTemporary) {
  test::TempDir dir;
  const std::string path = dir.file("out.bin");
  {
    AtomicFileWriter first(path);
    first.write_bytes("old", 3);
    first.commit();
  }
  try {
    AtomicFileWriter second(path);
    second.write_bytes(std::string(3 << 20, 'x').data(), 3 << 20);  // flushed to the temporary
    throw std::runtime_error("interrupted");
  } catch (const std::runtime_error&) {
  }
  EXPECT_EQ(read_all(path), "old");
  int files = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir.path())) {
    (void)entry;
    ++files;
  }
  EXPECT_EQ(files, 1) << "the temporary file must be removed";
}

TEST(BinaryReader, TruncationIsAClearError) {
  test::TempDir dir;
  const std::string path = dir.file("short.bin");
  {
    AtomicFileWriter out(path);
    out.write<uint16_t>(7);
    out.commit();
  }
  BinaryReader in(path, "dataset");
  EXPECT_EQ(in.read<uint16_t>(), 7);
  try {
    in.read<uint64_t>();
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("truncated"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
  }
}

TEST(BinaryReader, MissingFileAndFolderAreClearErrors) {
  test::TempDir dir;
  EXPECT_THROW(BinaryReader(dir.file("nope.bin"), "dataset"), Error);
  EXPECT_THROW(BinaryReader(dir.path().string(), "dataset"), Error);
}

TEST(Checksum, StreamingEqualsOneShot) {
  const std::string text = "the quick brown fox jumps over the lazy dog";
  StreamingChecksum streaming;
  streaming.update(text.data(), 10);
  streaming.update(text.data() + 10, text.size() - 10);
  EXPECT_EQ(streaming.digest(), checksum64(text.data(), text.size()));
  EXPECT_NE(checksum64(text.data(), text.size()), checksum64(text.data(), text.size() - 1));
}

}  // namespace
}  // namespace slgp
