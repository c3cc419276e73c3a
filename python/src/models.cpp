// slgp.Models: the learned models of a map (bundled or a run folder's) and
// their networks, callable on numpy batches — world_model.predict(states,
// latents), classifier(states, latents), decoder(states, latents) — with
// state_dict() / load_state_dict() of numpy arrays named as the PyTorch
// modules of python/slgp/torch_models.py name them (docs/PYTHON.md).
#include <cmath>
#include <filesystem>
#include <regex>

#include <fmt/format.h>
#include <pybind11/stl.h>

#include "binding.h"
#include "model_options.h"
#include "run_folder.h"
#include "slgp/engine/binary_io.h"
#include "slgp/engine/error.h"
#include "slgp/engine/nn/checkpoint.h"

namespace slgp::python {

namespace {

using Holder = std::shared_ptr<ModelsHolder>;

// A batch (n, k) of float32 rows from a 2-D array, or one row (k,) as n = 1.
struct Batch {
  py::array_t<float, py::array::c_style | py::array::forcecast> array;
  Eigen::Index n = 0;
  bool single = false;
  nn::ConstMatrixRef ref() const {
    return nn::ConstMatrixRef(Eigen::Map<const nn::Matrix>(array.data(), array.size() / std::max<Eigen::Index>(1, n), n));
  }
};

Batch batch_argument(const py::handle& value, int k, const char* what) {
  Batch b;
  b.array = py::array_t<float, py::array::c_style | py::array::forcecast>::ensure(value);
  if (!b.array) raise_value_error(fmt::format("{} must be an array of numbers of shape (n, {})", what, k));
  if (b.array.ndim() == 1 && b.array.shape(0) == k) {
    b.n = 1;
    b.single = true;
  } else if (b.array.ndim() == 2 && b.array.shape(1) == k) {
    b.n = b.array.shape(0);
  } else {
    std::string shape;
    for (py::ssize_t d = 0; d < b.array.ndim(); ++d) shape += (d ? ", " : "") + std::to_string(b.array.shape(d));
    raise_value_error(fmt::format("{} must have shape (n, {}) (got ({}))", what, k, shape));
  }
  const float* d = b.array.data();
  for (py::ssize_t i = 0; i < b.array.size(); ++i) {
    if (!std::isfinite(d[i])) raise_value_error(fmt::format("{} has a number that is not finite (row {})", what, i / k));
  }
  return b;
}

void require_same_n(const Batch& a, const Batch& b) {
  if (a.n != b.n) raise_value_error(fmt::format("states and latents must have as many rows ({} vs {})", a.n, b.n));
}

// A (rows, n) column-major result as a numpy (n, rows) array owning the matrix, no copy.
py::array result_array(nn::Matrix&& m, bool single, bool squeeze_rows) {
  auto* owned = new nn::Matrix(std::move(m));
  py::capsule owner(owned, [](void* p) { delete static_cast<nn::Matrix*>(p); });
  const py::ssize_t rows = owned->rows(), n = owned->cols();
  const py::ssize_t f = sizeof(float);
  if (squeeze_rows && rows == 1) {
    if (single) return array_view(owned->data(), {}, {}, owner, true);
    return array_view(owned->data(), {n}, {f}, owner, true);
  }
  if (single) return array_view(owned->data(), {rows}, {f}, owner, true);
  return array_view(owned->data(), {n, rows}, {rows * f, f}, owner, true);
}

// Checkpoint tensor names → PyTorch names: "P.linearI.*" → "P.{I s}.*",
// "P.normI.gain/bias" → "P.{I s + 1}.weight/bias", s the layers per hidden
// block of the nn.Sequential (Linear, LayerNorm?, ReLU, Dropout?).
std::string torch_name(const std::string& name, const nlohmann::json& metadata) {
  static const std::regex pattern(R"(^(\w+)\.(linear|norm)(\d+)\.(weight|bias|gain)$)");
  std::smatch m;
  if (!std::regex_match(name, m, pattern)) return name;  // normalisers keep their names
  const nlohmann::json& config = metadata.at("networks").at(m[1].str());
  const int stride = 2 + (config.value("layer_norm", true) ? 1 : 0) + (config.value("dropout", 0.0) > 0 ? 1 : 0);
  const int layer = std::stoi(m[3].str());
  const bool norm = m[2].str() == "norm";
  const std::string field = m[4].str() == "gain" ? "weight" : m[4].str();
  return fmt::format("{}.{}.{}", m[1].str(), layer * stride + (norm ? 1 : 0), field);
}

// The network as torch names → arrays (copies: a snapshot of the weights).
py::dict state_dict_of(const nn::Checkpoint& checkpoint) {
  py::dict d;
  for (const nn::NamedTensor& t : checkpoint.tensors) {
    const std::string name = torch_name(t.name, checkpoint.metadata);
    const bool vector = t.value.cols() == 1;  // biases, LayerNorm gains, normalisers: torch's (n,)
    py::array_t<float> a;
    if (vector) {
      a = py::array_t<float>(t.value.rows());
      std::copy(t.value.data(), t.value.data() + t.value.size(), a.mutable_data());
    } else {
      a = py::array_t<float>({t.value.rows(), t.value.cols()});
      auto w = a.mutable_unchecked<2>();
      for (Eigen::Index i = 0; i < t.value.rows(); ++i)
        for (Eigen::Index j = 0; j < t.value.cols(); ++j) w(i, j) = t.value(i, j);
    }
    d[py::str(name)] = a;
  }
  return d;
}

// A checkpoint like `current` with every tensor taken from `state` (torch names).
nn::Checkpoint checkpoint_from(const nn::Checkpoint& current, const py::dict& state, bool strict) {
  nn::Checkpoint out;
  out.kind = current.kind;
  out.metadata = current.metadata;
  std::vector<std::string> used;
  for (const nn::NamedTensor& t : current.tensors) {
    const std::string name = torch_name(t.name, current.metadata);
    if (!state.contains(py::str(name))) {
      if (strict) raise_value_error(fmt::format("load_state_dict: '{}' is missing", name));
      out.add(t.name, t.value);
      continue;
    }
    used.push_back(name);
    py::object value = state[py::str(name)];
    if (py::hasattr(value, "detach")) value = value.attr("detach")().attr("cpu")().attr("numpy")();  // a torch tensor
    auto a = py::array_t<float, py::array::c_style | py::array::forcecast>::ensure(value);
    if (!a) raise_value_error(fmt::format("load_state_dict: '{}' is not an array of numbers", name));
    const bool vector = t.value.cols() == 1;
    const bool shape_ok = vector ? (a.ndim() == 1 && a.shape(0) == t.value.rows()) ||
                                       (a.ndim() == 2 && a.shape(0) == t.value.rows() && a.shape(1) == 1)
                                 : a.ndim() == 2 && a.shape(0) == t.value.rows() && a.shape(1) == t.value.cols();
    if (!shape_ok) {
      raise_value_error(fmt::format("load_state_dict: '{}' must have shape {} (got {})", name,
                                    vector ? fmt::format("({},)", t.value.rows())
                                           : fmt::format("({}, {})", t.value.rows(), t.value.cols()),
                                    std::string(py::str(py::reinterpret_borrow<py::object>(a).attr("shape")))));
    }
    nn::Matrix m(t.value.rows(), t.value.cols());
    for (Eigen::Index i = 0; i < m.rows(); ++i) {
      for (Eigen::Index j = 0; j < m.cols(); ++j) {
        const float v = a.data()[i * m.cols() + j];  // row-major (rows, cols), or (rows,)
        if (!std::isfinite(v)) raise_value_error(fmt::format("load_state_dict: '{}' has a number that is not finite", name));
        m(i, j) = v;
      }
    }
    out.add(t.name, m);
  }
  if (strict) {
    for (const auto& [key, value] : state) {
      const std::string k = py::str(key);
      if (std::find(used.begin(), used.end(), k) == used.end()) {
        raise_value_error(fmt::format("load_state_dict: unexpected key '{}'", k));
      }
    }
  }
  return out;
}

// After weights changed from Python, τ was certified for other weights.
void mark_uncalibrated(planner::PlanningModels& models, const char* which) {
  models.threshold = planner::kPaperThreshold;
  models.paper_threshold.reset();
  models.calibrated = false;
  models.threshold_source = fmt::format(
      "uncalibrated: the {} was loaded from Python (load_state_dict), so τ is the paper's 0.407 until "
      "slgp.calibrate certifies one for these weights",
      which);
  models.threshold_scope.clear();
}

enum class Network { kWorldModel, kDropoutWorldModel, kClassifier, kDecoder };

struct NetworkView {
  Holder holder;
  Network which;

  models::WorldModel& world_model() const {
    if (which == Network::kDropoutWorldModel) return *holder->models.dropout_world_model;
    return holder->models.world_model;
  }
  models::StateLatentNetwork& network() const {
    return which == Network::kClassifier ? holder->models.classifier.network() : holder->models.action_decoder.network();
  }
  bool is_world_model() const { return which == Network::kWorldModel || which == Network::kDropoutWorldModel; }
  int latent() const { return is_world_model() ? world_model().latent() : network().latent(); }
  const models::StateInput& state_input() const {
    return is_world_model() ? world_model().state_input() : network().state_input();
  }
  nn::Checkpoint checkpoint() const {
    nn::Checkpoint c;
    c.kind = is_world_model() ? "world_model" : which == Network::kClassifier ? "safety_classifier" : "action_decoder";
    if (is_world_model()) world_model().save(c);
    else network().save(c);
    return c;
  }
  const char* title() const {
    switch (which) {
      case Network::kWorldModel: return "world model";
      case Network::kDropoutWorldModel: return "dropout world model";
      case Network::kClassifier: return "safety classifier";
      case Network::kDecoder: return "action decoder";
    }
    return "";
  }
};

py::array predict(const NetworkView& v, const py::handle& states, const py::handle& latents, std::optional<uint64_t> seed) {
  const Batch s = batch_argument(states, models::kStateDim, "states");
  const Batch z = batch_argument(latents, v.latent(), "latents");
  require_same_n(s, z);
  nn::Matrix out(models::kStateDim, s.n);
  {
    py::gil_scoped_release release;
    std::lock_guard lock(v.holder->mutex);
    std::optional<Rng> rng;
    if (seed) rng.emplace(*seed);
    v.world_model().predict_next(out, s.ref(), z.ref(), rng ? &*rng : nullptr);
  }
  return result_array(std::move(out), s.single, false);
}

py::array encode(const NetworkView& v, const py::handle& states, const py::handle& next_states) {
  const Batch s = batch_argument(states, models::kStateDim, "states");
  const Batch s2 = batch_argument(next_states, models::kStateDim, "next_states");
  if (s.n != s2.n) raise_value_error("states and next_states must have as many rows");
  nn::Matrix out(v.latent(), s.n);
  {
    py::gil_scoped_release release;
    std::lock_guard lock(v.holder->mutex);
    v.world_model().encode_mean(out, s.ref(), s2.ref());
  }
  return result_array(std::move(out), s.single, false);
}

py::array features(const NetworkView& v, const py::handle& states) {
  const Batch s = batch_argument(states, models::kStateDim, "states");
  nn::Matrix out(v.state_input().dim(), s.n);
  {
    auto lock = lock_releasing_gil(v.holder->mutex);
    v.state_input().make(out, s.ref());
  }
  return result_array(std::move(out), s.single, false);
}

py::array call_network(const NetworkView& v, const py::handle& states, const py::handle& latents) {
  const Batch s = batch_argument(states, models::kStateDim, "states");
  const Batch z = batch_argument(latents, v.latent(), "latents");
  require_same_n(s, z);
  nn::Matrix out(v.which == Network::kClassifier ? 1 : 2, s.n);
  {
    py::gil_scoped_release release;
    std::lock_guard lock(v.holder->mutex);
    if (v.which == Network::kClassifier) v.holder->models.classifier.probability_safe(out, s.ref(), z.ref());
    else v.holder->models.action_decoder.act(out, s.ref(), z.ref());
  }
  return result_array(std::move(out), s.single, true);
}

void load_state(const NetworkView& v, const py::dict& state, bool strict) {
  const nn::Checkpoint current = v.checkpoint();
  const nn::Checkpoint next = checkpoint_from(current, state, strict);
  auto lock = lock_releasing_gil(v.holder->mutex);
  if (v.is_world_model()) v.world_model().load(next);
  else v.network().load(next);
  mark_uncalibrated(v.holder->models, v.title());
  v.holder->modified = true;
}

// The metadata of a checkpoint file (its data, its map, its training), or an empty object.
nlohmann::json file_metadata(const std::string& path, const char* kind) {
  std::error_code ec;
  if (path.empty() || !std::filesystem::exists(path, ec)) return nlohmann::json::object();
  nlohmann::json metadata = nn::load_checkpoint(path, kind).metadata;
  for (const char* owned : {"networks", "world_model", "network"}) metadata.erase(owned);  // save() writes them
  return metadata;
}

// Writes the models as a run folder (RUN/wm, RUN/clf, RUN/map.map), each
// checkpoint with the metadata of the one it was read from, so the program
// (`slgp calibrate --run RUN`, `slgp evaluate --run RUN`) takes them.
void save_models(const Holder& h, const std::string& run) {
  std::lock_guard lock(h->mutex);
  const app::RunFolder folder{run};
  for (const std::string& dir : {folder.world_model(), folder.classifier()}) {
    std::error_code ec;
    std::filesystem::create_directories(dir, ec);
    if (ec) throw Error(fmt::format("cannot make the folder {}: {}", dir, ec.message()));
  }
  nlohmann::json python = {{"saved_from_python", true}, {"weights_changed_in_python", h->modified}};
  const auto with = [&](nlohmann::json metadata) {
    metadata["python"] = python;
    return metadata;
  };
  const planner::PlanningModels& m = h->models;
  m.world_model.save_file(folder.world_model() + "/world_model.ckpt",
                          with(file_metadata(h->wm_dir + "/world_model.ckpt", models::kWorldModelKind)));
  if (m.dropout_world_model) {
    m.dropout_world_model->save_file(folder.world_model() + "/world_model_dropout.ckpt",
                                     with(file_metadata(h->wm_dir + "/world_model_dropout.ckpt", models::kWorldModelKind)));
  }
  m.action_decoder.save_file(folder.world_model() + "/action_decoder.ckpt",
                             with(file_metadata(h->wm_dir + "/action_decoder.ckpt", models::kActionDecoderKind)));
  m.classifier.save_file(folder.classifier() + "/safety_classifier.ckpt",
                         with(file_metadata(h->clf_dir + "/safety_classifier.ckpt", models::kSafetyClassifierKind)));
  AtomicFileWriter map_file(folder.root + "/map.map");
  map_file.write_bytes(m.maze.text().data(), m.maze.text().size());
  map_file.commit();
}

planner::PlanningModels load_bundled(const maze::Maze& maze, const std::string& choice, std::string& root) {
  if (choice != "auto" && choice != "map" && choice != "general") {
    raise_value_error(fmt::format("models must be 'auto', 'map' or 'general' (got '{}')", choice));
  }
  app::BundledChoice chosen = app::choose_bundled_models(maze, choice, "models", "");
  root = chosen.root;
  planner::PlanningModels models = planner::load_planning_models(root + "/wm", root + "/clf", root + "/calib",
                                                                 planner::CalibrationUse::kRequired, maze);
  models.label = std::move(chosen.label);
  return models;
}

planner::CalibrationUse calibration_use(const std::string& name) {
  if (name == "required") return planner::CalibrationUse::kRequired;
  if (name == "if_present") return planner::CalibrationUse::kIfPresent;
  if (name == "uncalibrated") return planner::CalibrationUse::kUncalibrated;
  raise_value_error(fmt::format("calibration must be 'required', 'if_present' or 'uncalibrated' (got '{}')", name));
}

void bind_network(py::module_& m) {
  py::class_<NetworkView>(m, "Network", "One network of a slgp.Models, callable on numpy batches (rows are samples).")
      .def_property_readonly("name", [](const NetworkView& v) { return std::string(v.title()); })
      .def_property_readonly("latent", &NetworkView::latent)
      .def_property_readonly("features",
                             [](const NetworkView& v) { return std::string(models::feature_kind_name(v.state_input().features().kind)); },
                             "What the network reads of the state: 'absolute' or 'egocentric'.")
      .def_property_readonly("input_dim", [](const NetworkView& v) { return v.state_input().dim(); })
      .def("state_input", &features, py::arg("states"),
           "The normalised features (n, input_dim) the network reads of states (n, 4) on the bound map.")
      .def("predict", &predict, py::arg("states"), py::arg("latents"), py::arg("seed") = py::none(),
           "World model: next states (n, 4) for states (n, 4) and latent actions (n, latent); with a seed and the "
           "dropout world model, one MC-dropout sample.")
      .def("encode", &encode, py::arg("states"), py::arg("next_states"),
           "World model: the latent action (n, latent), mean of q(z | s, s').")
      .def("__call__",
           [](const NetworkView& v, const py::handle& states, const py::handle& latents) -> py::object {
             if (v.is_world_model()) return predict(v, states, latents, std::nullopt);
             return call_network(v, states, latents);
           },
           py::arg("states"), py::arg("latents"),
           "The world model's next states, the classifier's P(safe) (n,), or the decoder's actions (n, 2).")
      .def("state_dict", [](const NetworkView& v) { return state_dict_of(v.checkpoint()); },
           "The weights and normalisers as numpy arrays, named as python/slgp/torch_models.py's modules name them.")
      .def("load_state_dict", &load_state, py::arg("state_dict"), py::arg("strict") = true,
           "Loads weights (numpy arrays or torch tensors) of the same shapes; the models' τ becomes the paper's, "
           "uncalibrated, until slgp.calibrate certifies one.")
      .def("config",
           [](const NetworkView& v) {
             const nn::Checkpoint c = v.checkpoint();
             nlohmann::json j = c.metadata;
             return to_python(j);
           },
           "The configs the checkpoint records (the networks' sizes, the features).");

}

}  // namespace

void bind_models(py::module_& m) {
  bind_network(m);
  py::class_<ModelsHolder, Holder>(m, "Models", "The learned models a planner uses: world model, classifier, decoder, τ.")
      .def_static(
          "bundled",
          [](const py::object& map, const std::string& models) {
            auto h = std::make_shared<ModelsHolder>();
            const maze::Maze maze = maze_argument(map);
            h->models = load_bundled(maze, models, h->bundled_root);
            h->wm_dir = h->bundled_root + "/wm";
            h->clf_dir = h->bundled_root + "/clf";
            return h;
          },
          py::arg("map") = py::none(), py::arg("models") = "auto",
          "The bundled models of a map (a slgp.Maze, a bundled map's name or a map file; None: ColorDoor); a map "
          "without its own plans with the bundled general models (models='map' or 'general' forces a choice).")
      .def_static(
          "load",
          [](const py::object& run_dir, const py::object& map, const std::string& calibration) {
            auto h = std::make_shared<ModelsHolder>();
            app::ModelOptions o;
            o.run = py::str(py::module_::import("os").attr("fspath")(run_dir));
            require_path(o.run, "run folder");
            require_path(o.run + "/wm/world_model.ckpt", "world model");
            if (!map.is_none()) {
              if (py::isinstance<maze::Maze>(map)) raise_value_error("Models.load takes the map as a file path");
              o.map = py::str(py::module_::import("os").attr("fspath")(map));
              require_path(o.map, "map file");
            }
            h->models = o.load(calibration_use(calibration));
            h->run_dir = o.run;
            h->wm_dir = o.wm_dir();
            h->clf_dir = o.clf_dir();
            return h;
          },
          py::arg("run_dir"), py::arg("map") = py::none(), py::arg("calibration") = "required",
          "A run folder's models (RUN/wm, RUN/clf, RUN/calib; its map.map is the map). calibration: 'required', "
          "'if_present' or 'uncalibrated' (the paper's τ, said in every output).")
      .def_property_readonly("world_model", [](const Holder& h) { return NetworkView{h, Network::kWorldModel}; })
      .def_property_readonly("dropout_world_model",
                             [](const Holder& h) -> py::object {
                               if (!h->models.dropout_world_model) return py::none();
                               return py::cast(NetworkView{h, Network::kDropoutWorldModel});
                             })
      .def_property_readonly("classifier", [](const Holder& h) { return NetworkView{h, Network::kClassifier}; })
      .def_property_readonly("decoder", [](const Holder& h) { return NetworkView{h, Network::kDecoder}; })
      .def_property_readonly("maze", [](const Holder& h) { return h->models.maze; })
      .def_property_readonly("threshold", [](const Holder& h) { return h->models.threshold; })
      .def_property_readonly("threshold_source", [](const Holder& h) { return h->models.threshold_source; })
      .def_property_readonly("threshold_scope", [](const Holder& h) { return h->models.threshold_scope; })
      .def_property_readonly("calibrated", [](const Holder& h) { return h->models.calibrated; })
      .def_property_readonly("label", [](const Holder& h) { return h->models.label; })
      .def_property_readonly("run_dir", [](const Holder& h) -> py::object {
        return h->run_dir.empty() ? py::object(py::none()) : py::object(py::str(h->run_dir));
      })
      .def_property_readonly("map_general", [](const Holder& h) { return h->models.map_general(); })
      .def(
          "bind",
          [](const Holder& h, const py::object& map) {
            if (!h->models.map_general()) {
              throw Error(fmt::format("these models read the absolute state of the map '{}': only map-general models "
                                      "plan on another map (slgp.Models.bundled(map) finds a map's models)",
                                      h->models.maze.name()));
            }
            auto copy = std::make_shared<ModelsHolder>();
            copy->models = h->models;
            copy->run_dir = h->run_dir;
            copy->wm_dir = h->wm_dir;
            copy->clf_dir = h->clf_dir;
            copy->modified = h->modified;
            copy->models.bind(maze_argument(map));
            return copy;
          },
          py::arg("map"), "Map-general models on another map (a new slgp.Models; τ's scope says what it covers).")
      .def(
          "save",
          [](const Holder& h, const py::object& run_dir) {
            const std::string run = py::str(py::module_::import("os").attr("fspath")(run_dir));
            py::gil_scoped_release release;
            save_models(h, run);
          },
          py::arg("run_dir"),
          "Writes the models as a run folder (RUN/wm, RUN/clf, RUN/map.map) that the program and Models.load read; "
          "`slgp.calibrate(RUN + '/calib', run=RUN, data=...)` then certifies τ for these weights.")
      .def("__repr__", [](const Holder& h) {
        return fmt::format("<slgp.Models {} on '{}', τ = {}{}>", h->models.label, h->models.maze.name(),
                           h->models.threshold, h->models.calibrated ? "" : " (uncalibrated)");
      });
}

}  // namespace slgp::python
