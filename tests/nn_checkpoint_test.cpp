// Checkpoint files: bit-identical round trips of an Mlp and of Adam's state,
// the error for every kind of bad file (each message checked for the words a
// user needs), and atomic writes that never leave a partial file behind.
#include <signal.h>
#include <sys/resource.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "nn_test_util.h"
#include "slgp/engine/error.h"
#include "slgp/engine/nn/adam.h"
#include "slgp/engine/nn/checkpoint.h"
#include "slgp/engine/nn/losses.h"
#include "slgp/engine/nn/mlp.h"

namespace slgp::nn {
namespace {

using ::testing::AllOf;
using ::testing::HasSubstr;
using testing::random_matrix;

constexpr char kKind[] = "world_model";
constexpr char kRetrainCommand[] = "slgp train-wm";
// Byte offsets in the header (checkpoint.h).
constexpr size_t kVersionOffset = 8;
constexpr size_t kHeaderBytes = 28;

const MlpConfig kConfig{.input = 3, .hidden = 16, .output = 2, .hidden_layers = 2};

// A fresh folder per test under the build tree.
std::filesystem::path test_folder() {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  const std::filesystem::path folder =
      std::filesystem::path(SLGP_TEST_BINARY_DIR) / "nn_checkpoint_test_files" / info->name();
  std::filesystem::remove_all(folder);
  std::filesystem::create_directories(folder);
  return folder;
}

std::vector<char> read_bytes(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void write_bytes(const std::filesystem::path& path, const std::vector<char>& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

struct TrainedMlp {
  Mlp mlp;
  AdamState adam_state;
};

// An Mlp after three Adam steps on random data, and the optimiser's state.
TrainedMlp make_trained_mlp(const MlpConfig& config) {
  TrainedMlp trained{Mlp(config), {}};
  Mlp& mlp = trained.mlp;
  Rng rng(1);
  mlp.init(rng);
  mlp.reserve(8);
  Adam adam(mlp.parameters());
  const Matrix x = random_matrix(config.input, 8, rng);        // (input, 8)
  const Matrix target = random_matrix(config.output, 8, rng);  // (output, 8)
  Matrix grad(config.output, 8);                               // (output, 8)
  for (int step = 0; step < 3; ++step) {
    mse_loss(grad, mlp.forward(x), target);
    mlp.backward(grad);
    adam.step();
    adam.zero_grad();
  }
  trained.adam_state = adam.state();
  return trained;
}

// Saves an Mlp with kConfig under network name "dynamics" and returns the path.
std::filesystem::path save_good_file(const std::filesystem::path& folder) {
  Checkpoint checkpoint;
  checkpoint.kind = kKind;
  make_trained_mlp(kConfig).mlp.save(checkpoint, "dynamics");
  const std::filesystem::path path = folder / "model.ckpt";
  save_checkpoint(path.string(), checkpoint);
  return path;
}

// The message of the slgp::Error that loading `path` throws.
std::string load_error(const std::filesystem::path& path, const std::string& kind = kKind) {
  try {
    const Checkpoint checkpoint = load_checkpoint(path.string(), kind, kRetrainCommand);
    Mlp mlp(kConfig);
    mlp.load(checkpoint, "dynamics");
  } catch (const Error& error) {
    return error.what();
  }
  ADD_FAILURE() << "loading " << path << " did not throw";
  return "";
}

std::string mlp_load_error(const Checkpoint& checkpoint, const MlpConfig& config, const std::string& name) {
  try {
    Mlp mlp(config);
    mlp.load(checkpoint, name);
  } catch (const Error& error) {
    return error.what();
  }
  ADD_FAILURE() << "loading network " << name << " did not throw";
  return "";
}

TEST(Checkpoint, MlpRoundTripIsBitIdentical) {
  const std::filesystem::path folder = test_folder();
  Mlp original = make_trained_mlp(kConfig).mlp;
  Checkpoint checkpoint;
  checkpoint.kind = kKind;
  checkpoint.metadata["training"] = {{"epochs", 3}, {"dataset", "colordoor-v1"}};
  original.save(checkpoint, "dynamics");
  const std::string path = (folder / "model.ckpt").string();
  save_checkpoint(path, checkpoint);

  const Checkpoint loaded = load_checkpoint(path, kKind, kRetrainCommand);
  EXPECT_EQ(loaded.kind, kKind);
  EXPECT_EQ(loaded.metadata["training"]["epochs"], 3);
  EXPECT_EQ(loaded.metadata["training"]["dataset"], "colordoor-v1");
  EXPECT_EQ(loaded.tensors.size(), checkpoint.tensors.size());
  const MlpConfig saved = Mlp::saved_config(loaded, "dynamics");
  EXPECT_EQ(saved, kConfig);
  Mlp restored(saved);
  restored.load(loaded, "dynamics");
  restored.reserve(8);
  Rng rng(2);
  const Matrix x = random_matrix(3, 20, rng);  // (3, 20)
  Matrix y_original(2, 20), y_restored(2, 20);
  original.predict(y_original, x);
  restored.predict(y_restored, x);
  EXPECT_EQ(y_original, y_restored) << "outputs must be bit-identical";
  const std::vector<Parameter*> a = original.parameters(), b = restored.parameters();
  for (size_t i = 0; i < a.size(); ++i) EXPECT_EQ(a[i]->value, b[i]->value) << a[i]->name;
}

TEST(Checkpoint, AdamRoundTripResumesIdentically) {
  const std::filesystem::path folder = test_folder();
  TrainedMlp trained = make_trained_mlp(kConfig);
  Mlp& mlp = trained.mlp;
  Adam adam(mlp.parameters());
  adam.set_state(trained.adam_state);
  ASSERT_EQ(adam.state().step, 3);
  Checkpoint checkpoint;
  checkpoint.kind = kKind;
  mlp.save(checkpoint, "dynamics");
  adam.save(checkpoint, "optimizer");
  const std::string path = (folder / "resume.ckpt").string();
  save_checkpoint(path, checkpoint);

  const Checkpoint loaded = load_checkpoint(path, kKind);
  Mlp resumed(kConfig);
  resumed.load(loaded, "dynamics");
  resumed.reserve(8);
  Adam resumed_adam(resumed.parameters());
  resumed_adam.load(loaded, "optimizer");
  EXPECT_EQ(resumed_adam.state().step, 3);
  for (size_t p = 0; p < adam.state().first_moment.size(); ++p) {
    EXPECT_EQ(resumed_adam.state().first_moment[p], adam.state().first_moment[p]);
    EXPECT_EQ(resumed_adam.state().second_moment[p], adam.state().second_moment[p]);
  }

  // One more identical step on both gives identical parameters.
  Rng rng(3);
  const Matrix x = random_matrix(3, 8, rng);       // (3, 8)
  const Matrix target = random_matrix(2, 8, rng);  // (2, 8)
  Matrix grad(2, 8);
  for (auto [network, optimizer] : {std::pair{&mlp, &adam}, std::pair{&resumed, &resumed_adam}}) {
    network->zero_grad();
    mse_loss(grad, network->forward(x), target);
    network->backward(grad);
    optimizer->step();
  }
  const std::vector<Parameter*> a = mlp.parameters(), b = resumed.parameters();
  for (size_t i = 0; i < a.size(); ++i) EXPECT_EQ(a[i]->value, b[i]->value) << a[i]->name;

  // State saved for another set of parameters is refused.
  Mlp other(MlpConfig{.input = 3, .hidden = 16, .output = 2, .hidden_layers = 1});
  Adam other_adam(other.parameters());
  try {
    other_adam.load(loaded, "optimizer");
    ADD_FAILURE() << "loading Adam state for different parameters did not throw";
  } catch (const Error& error) {
    EXPECT_THAT(error.what(), AllOf(HasSubstr("optimizer state 'optimizer'"), HasSubstr("parameters")));
  }
}

// A network config whose integers are floats far outside int (a fuzz finding:
// nlohmann's get<int>() casts them, which is undefined) is a clear error.
TEST(Checkpoint, ConfigIntegersAreCheckedBeforeConversion) {
  const nlohmann::json good = {{"input", 4}, {"hidden", 8}, {"output", 1}, {"hidden_layers", 2},
                               {"layer_norm", true}, {"dropout", 0.0}};
  EXPECT_EQ(good.get<MlpConfig>().hidden, 8);
  for (const nlohmann::json& bad : {nlohmann::json(4.18447e20), nlohmann::json(-3), nlohmann::json(2.5),
                                    nlohmann::json(uint64_t{1} << 40), nlohmann::json("8")}) {
    nlohmann::json config = good;
    config["hidden"] = bad;
    EXPECT_THROW(config.get<MlpConfig>(), Error) << bad.dump();
  }
}

TEST(Checkpoint, TruncatedFile) {
  const std::filesystem::path path = save_good_file(test_folder());
  std::vector<char> bytes = read_bytes(path);
  bytes.resize(bytes.size() / 2);
  write_bytes(path, bytes);
  EXPECT_THAT(load_error(path), AllOf(HasSubstr(path.string()), HasSubstr("truncated"), HasSubstr("slgp train-wm")));

  bytes.resize(kHeaderBytes - 4);
  write_bytes(path, bytes);
  EXPECT_THAT(load_error(path), HasSubstr("truncated"));
}

TEST(Checkpoint, FlippedByteIsCorrupted) {
  const std::filesystem::path path = save_good_file(test_folder());
  std::vector<char> bytes = read_bytes(path);
  bytes[bytes.size() - 7] ^= 0x10;  // inside the last tensor's data
  write_bytes(path, bytes);
  EXPECT_THAT(load_error(path), AllOf(HasSubstr("corrupted"), HasSubstr("checksum")));
}

TEST(Checkpoint, WrongMagic) {
  const std::filesystem::path folder = test_folder();
  const std::filesystem::path path = folder / "not_a_checkpoint.ckpt";
  write_bytes(path, std::vector<char>(100, 'x'));
  EXPECT_THAT(load_error(path), HasSubstr("not an SLGP checkpoint"));
  write_bytes(path, {'S', 'L', 'G'});
  EXPECT_THAT(load_error(path), HasSubstr("truncated")) << "a prefix of the magic is a cut-off file";
  write_bytes(path, {});
  EXPECT_THAT(load_error(path), HasSubstr("empty"));
  EXPECT_THAT(load_error(folder / "missing.ckpt"), HasSubstr("does not exist"));
}

TEST(Checkpoint, VersionFromOlderOrNewerBuild) {
  const std::filesystem::path path = save_good_file(test_folder());
  std::vector<char> bytes = read_bytes(path);
  const std::vector<char> good = bytes;
  const uint32_t old_version = 0;
  std::memcpy(&bytes[kVersionOffset], &old_version, sizeof(old_version));
  write_bytes(path, bytes);
  EXPECT_THAT(load_error(path), AllOf(HasSubstr("checkpoint v0 from an older build"), HasSubstr("retrain it"),
                                      HasSubstr("`slgp train-wm`")));

  bytes = good;
  const uint32_t new_version = kCheckpointVersion + 1;
  std::memcpy(&bytes[kVersionOffset], &new_version, sizeof(new_version));
  write_bytes(path, bytes);
  EXPECT_THAT(load_error(path), AllOf(HasSubstr("checkpoint v2 from a newer build"), HasSubstr("reads v1"),
                                      HasSubstr("retrain it with this one")));
}

TEST(Checkpoint, WrongKind) {
  const std::filesystem::path path = save_good_file(test_folder());
  EXPECT_THAT(load_error(path, "policy"),
              AllOf(HasSubstr("holds a 'world_model' checkpoint"), HasSubstr("not the 'policy' checkpoint")));
}

TEST(Checkpoint, ShapeMismatchNamesTensorAndBothShapes) {
  const std::filesystem::path path = save_good_file(test_folder());
  const Checkpoint checkpoint = load_checkpoint(path.string(), kKind, kRetrainCommand);
  MlpConfig wider = kConfig;
  wider.hidden = 32;
  EXPECT_THAT(mlp_load_error(checkpoint, wider, "dynamics"),
              AllOf(HasSubstr("shape mismatch"), HasSubstr("'dynamics.linear0.weight'"), HasSubstr("(16, 3)"),
                    HasSubstr("(32, 3)"), HasSubstr("slgp train-wm")));
}

TEST(Checkpoint, MissingTensorNetworkOrConfigMismatch) {
  const std::filesystem::path path = save_good_file(test_folder());
  const Checkpoint checkpoint = load_checkpoint(path.string(), kKind);
  MlpConfig without_norm = kConfig;
  without_norm.layer_norm = false;
  Checkpoint saved_without_norm;
  saved_without_norm.kind = kKind;
  make_trained_mlp(without_norm).mlp.save(saved_without_norm, "dynamics");
  EXPECT_THAT(mlp_load_error(saved_without_norm, kConfig, "dynamics"),
              AllOf(HasSubstr("missing tensor 'dynamics.norm0.gain'"), HasSubstr("retrain it")));

  EXPECT_THAT(mlp_load_error(checkpoint, kConfig, "policy_head"), HasSubstr("no network 'policy_head'"));
  EXPECT_THAT(mlp_load_error(checkpoint, without_norm, "dynamics"),
              HasSubstr("layer_norm is true in the file but false here"));
  MlpConfig with_dropout = kConfig;
  with_dropout.dropout = 0.1f;
  EXPECT_THAT(mlp_load_error(checkpoint, with_dropout, "dynamics"),
              AllOf(HasSubstr("different config"), HasSubstr("dropout is 0.0 in the file but 0.1 here")));
}

TEST(Checkpoint, FailedWriteLeavesNoFileUnderTheFinalName) {
  const std::filesystem::path folder = test_folder();
  Checkpoint big;
  big.kind = kKind;
  big.add("weights", Matrix::Constant(1000, 400, 1.0f));  // 1.6 MB

  // A write that fails half-way: the file-size limit makes write() fail with EFBIG.
  const std::filesystem::path path = folder / "big.ckpt";
  rlimit original_limit{};
  ASSERT_EQ(getrlimit(RLIMIT_FSIZE, &original_limit), 0);
  rlimit small_limit = original_limit;
  small_limit.rlim_cur = 64 * 1024;
  const auto original_handler = signal(SIGXFSZ, SIG_IGN);
  ASSERT_EQ(setrlimit(RLIMIT_FSIZE, &small_limit), 0);
  bool threw = false;
  try {
    save_checkpoint(path.string(), big);
  } catch (const Error&) {
    threw = true;
  }
  ASSERT_EQ(setrlimit(RLIMIT_FSIZE, &original_limit), 0);
  signal(SIGXFSZ, original_handler);
  EXPECT_TRUE(threw);
  EXPECT_FALSE(std::filesystem::exists(path));
  EXPECT_TRUE(std::filesystem::is_empty(folder)) << "the temporary file was left behind";

  // A failed write over an existing checkpoint keeps the old one loadable.
  const std::filesystem::path good = save_good_file(folder);
  ASSERT_EQ(setrlimit(RLIMIT_FSIZE, &small_limit), 0);
  signal(SIGXFSZ, SIG_IGN);
  EXPECT_THROW(save_checkpoint(good.string(), big), Error);
  ASSERT_EQ(setrlimit(RLIMIT_FSIZE, &original_limit), 0);
  signal(SIGXFSZ, original_handler);
  EXPECT_NO_THROW(load_checkpoint(good.string(), kKind));

  // A folder that cannot be created.
  write_bytes(folder / "a_file", {'x'});
  EXPECT_THROW(save_checkpoint((folder / "a_file" / "model.ckpt").string(), big), Error);
  EXPECT_FALSE(std::filesystem::exists(folder / "a_file" / "model.ckpt"));
}

TEST(Checkpoint, DuplicateTensorNameIsAProgrammingError) {
  Checkpoint checkpoint;
  checkpoint.add("a", Matrix::Zero(1, 1));
  EXPECT_THROW(checkpoint.add("a", Matrix::Zero(1, 1)), std::invalid_argument);
  EXPECT_TRUE(checkpoint.contains("a"));
  EXPECT_THROW(checkpoint.get("b"), Error);
}

}  // namespace
}  // namespace slgp::nn
