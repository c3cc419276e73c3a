// `slgp render-demo --out DIR`: one figure of each kind (maze with CEM
// rollouts, confusion matrix, line plot, bar chart, scatter, heatmap) drawn
// from synthetic data, so anyone can check the off-screen renderer here.
#include <chrono>
#include <filesystem>
#include <memory>

#include <fmt/format.h>

#include "cli_common.h"
#include "commands.h"
#include "slgp/engine/error.h"
#include "slgp/render/demo_figures.h"
#include "slgp/render/gl_renderer.h"

namespace slgp::app {
namespace {

struct RenderDemoOptions {
  std::string out;
  int samples = 4;
  std::string platform;
  bool json = false;
};

void run_render_demo(const RenderDemoOptions& o) {
  if (o.samples < 1 || o.samples > 16) throw Error(fmt::format("--samples must be between 1 and 16 (got {})", o.samples));
  // Scenes first: they need only the CPU and the bundled font.
  std::vector<render::NamedScene> figures = render::demo_figures();
  render::RendererOptions options;
  options.samples = o.samples;
  options.platform = o.platform;
  const auto opened = std::chrono::steady_clock::now();
  render::Renderer renderer(options);
  const double context_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - opened).count();
  const render::RendererInfo& info = renderer.info();

  nlohmann::ordered_json files = nlohmann::ordered_json::array();
  if (!o.json) {
    fmt::print("renderer: {} | {} | {} | {}x MSAA (context {:.0f} ms)\n", info.platform, info.gl_renderer,
               info.gl_version, info.samples, context_ms);
  }
  for (const render::NamedScene& figure : figures) {
    const std::string path = (std::filesystem::path(o.out) / (figure.name + ".png")).string();
    const auto start = std::chrono::steady_clock::now();
    renderer.render_png(figure.scene, path);
    const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    files.push_back({{"name", figure.name},
                     {"path", path},
                     {"width", figure.scene.width()},
                     {"height", figure.scene.height()},
                     {"primitives", figure.scene.primitives().size()},
                     {"milliseconds", std::round(ms * 10) / 10}});
    if (!o.json) {
      fmt::print("wrote {}  ({}x{}, {} primitives, {:.1f} ms)\n", path, figure.scene.width(), figure.scene.height(),
                 figure.scene.primitives().size(), ms);
    }
  }
  if (o.json) {
    print_json({{"renderer",
                 {{"platform", info.platform},
                  {"egl_vendor", info.egl_vendor},
                  {"gl_renderer", info.gl_renderer},
                  {"gl_version", info.gl_version},
                  {"samples", info.samples},
                  {"context_milliseconds", std::round(context_ms * 10) / 10}}},
                {"files", files}});
  }
}

}  // namespace

void register_render_demo_command(CLI::App& app) {
  auto o = std::make_shared<RenderDemoOptions>();
  auto* cmd = app.add_subcommand("render-demo", "Draw one figure of each kind from synthetic data (checks the renderer)");
  cmd->add_option("--out", o->out, "Folder for the PNG files (created if missing)")->required();
  cmd->add_option("--samples", o->samples, "MSAA samples (1 disables antialiasing)")->capture_default_str();
  cmd->add_option("--platform", o->platform, "EGL platform: auto, device, surfaceless or default (default: "
                                             "$SLGP_EGL_PLATFORM or auto)");
  cmd->add_flag("--json", o->json, "List the files written as JSON");
  cmd->callback([o] { run_render_demo(*o); });
}

}  // namespace slgp::app
