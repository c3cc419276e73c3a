// Versioned checkpoint files: a kind string, JSON metadata (configs, training
// info) and named float tensors, behind a header with magic, format version,
// payload size and checksum. Files are written atomically. Every problem with a
// file is an slgp::Error that names the file, says what is wrong and what to do.
// This module knows nothing of networks; Mlp and Adam store themselves into a
// Checkpoint (mlp.h, adam.h).
//
// Layout (little-endian):
//   header:  char magic[8] "SLGPCKPT" | uint32 version | uint64 payload_bytes |
//            uint64 checksum64(payload)
//   payload: uint32 kind_bytes, kind | uint64 metadata_bytes, metadata JSON |
//            uint32 tensor_count, then per tensor:
//            uint32 name_bytes, name | int64 rows | int64 cols | float[rows*cols]
//            (column-major)
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "slgp/engine/nn/tensor.h"

namespace slgp::nn {

inline constexpr char kCheckpointMagic[8] = {'S', 'L', 'G', 'P', 'C', 'K', 'P', 'T'};
inline constexpr uint32_t kCheckpointVersion = 1;

struct NamedTensor {
  std::string name;
  Matrix value;
};

struct Checkpoint {
  std::string kind;                                    // what the file holds, e.g. "world_model"
  nlohmann::json metadata = nlohmann::json::object();  // configs and training info
  std::vector<NamedTensor> tensors;
  std::string source_path;      // file it was loaded from; empty when built in memory
  std::string retrain_command;  // e.g. "slgp train-wm", suggested in error messages

  // Adds a tensor; a name used twice is a programming error (std::invalid_argument).
  void add(const std::string& name, const Matrix& value);
  bool contains(const std::string& name) const;
  // The tensor called `name`; throws slgp::Error when it is missing.
  const Matrix& get(const std::string& name) const;
  // As get(name), and throws slgp::Error naming the tensor and both shapes
  // when its shape is not (rows, cols).
  const Matrix& get(const std::string& name, Eigen::Index rows, Eigen::Index cols) const;
  // "retrain it (e.g. re-run `COMMAND`)", for messages about unusable files.
  std::string retrain_hint() const;
  // Throws slgp::Error "checkpoint file PATH: PROBLEM".
  [[noreturn]] void fail(const std::string& problem) const;
};

// Writes atomically: an interrupted or failed write leaves any previous file
// under `path` untouched and no new file there.
void save_checkpoint(const std::string& path, const Checkpoint& checkpoint);

// Writes a model that fills a Checkpoint (model.save(checkpoint)) to `path`
// as a checkpoint of `kind`, its metadata starting from `extra_metadata`.
template <typename Model>
void save_model_file(const Model& model, const std::string& path, const std::string& kind,
                     const nlohmann::json& extra_metadata) {
  Checkpoint checkpoint;
  checkpoint.kind = kind;
  checkpoint.metadata = extra_metadata.is_object() ? extra_metadata : nlohmann::json::object();
  model.save(checkpoint);
  save_checkpoint(path, checkpoint);
}

// Reads and verifies a checkpoint of `expected_kind`. `retrain_command` (e.g.
// "slgp train-wm") goes into the messages for files this build cannot use.
Checkpoint load_checkpoint(const std::string& path, const std::string& expected_kind,
                           const std::string& retrain_command = "");

}  // namespace slgp::nn
