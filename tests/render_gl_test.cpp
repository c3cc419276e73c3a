// The GL backend, at three levels: exact pixels of simple primitives, "not
// blank" on small renders, and golden PNGs of a maze and a plot compared with
// a tolerance; plus the platform search, its error when no EGL display opens,
// and `slgp render-demo` end to end. GL tests skip (saying why) only when no
// EGL display can be opened. Regenerate the goldens with
//   SLGP_UPDATE_GOLDEN=1 build/tests/render_gl_test --gtest_filter='*Golden*'
#include <cstdlib>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "render_test_util.h"
#include "slgp/engine/error.h"
#include "slgp/engine/maze.h"
#include "slgp/render/demo_figures.h"
#include "slgp/render/figures.h"
#include "slgp/render/gl_renderer.h"
#include "test_util.h"

namespace slgp {
namespace {

using namespace render;
using test::GlTest;
using test::kBlendTolerance;

void expect_pixel(const Image& image, int x, int y, Rgba expected, int tolerance = 0) {
  const Rgba got = image.at(x, y);
  const auto near = [tolerance](int a, int b) { return std::abs(a - b) <= tolerance; };
  EXPECT_TRUE(near(got.r, expected.r) && near(got.g, expected.g) && near(got.b, expected.b) && near(got.a, expected.a))
      << "pixel (" << x << ", " << y << ") is " << int(got.r) << "," << int(got.g) << "," << int(got.b) << ","
      << int(got.a) << "; expected " << int(expected.r) << "," << int(expected.g) << "," << int(expected.b) << ","
      << int(expected.a);
}

// Pixels that differ from the background.
int inked_pixels(const Image& image, Rgba background, Rect* bounds = nullptr) {
  int n = 0;
  int x0 = image.width, y0 = image.height, x1 = -1, y1 = -1;
  for (int y = 0; y < image.height; ++y) {
    for (int x = 0; x < image.width; ++x) {
      if (image.at(x, y) == background) continue;
      ++n;
      x0 = std::min(x0, x), y0 = std::min(y0, y), x1 = std::max(x1, x), y1 = std::max(y1, y);
    }
  }
  if (bounds) *bounds = Rect::from_corners(static_cast<float>(x0), static_cast<float>(y0), x1 + 1.0f, y1 + 1.0f);
  return n;
}

TEST_F(GlTest, ReportsWhatItRunsOn) {
  const RendererInfo& info = renderer().info();
  EXPECT_FALSE(info.platform.empty());
  EXPECT_NE(info.gl_version.find("OpenGL ES"), std::string::npos) << info.gl_version;
  EXPECT_GE(info.samples, 1);
  EXPECT_GE(info.max_size, 2048);
  std::cout << "renderer: " << info.platform << " | " << info.gl_renderer << " | " << info.gl_version << " | "
            << info.samples << "x MSAA\n";
}

// ---- Level 1: exact pixels --------------------------------------------------

TEST_F(GlTest, BackgroundIsExact) {
  const Rgba bg{10, 20, 30, 255};
  const Image image = renderer().render(Scene(16, 12, bg));
  ASSERT_EQ(image.width, 16);
  ASSERT_EQ(image.height, 12);
  for (int y = 0; y < 12; ++y) {
    for (int x = 0; x < 16; ++x) expect_pixel(image, x, y, bg);
  }
}

TEST_F(GlTest, PixelAlignedRectIsExactAndTopLeftOrigin) {
  Scene scene(32, 24, palette::kWhite);
  const Rgba red{230, 10, 20, 255};
  scene.add_rect({4, 6, 10, 8}, red);  // covers x 4..13, y 6..13
  const Image image = renderer().render(scene);
  for (int y = 0; y < 24; ++y) {
    for (int x = 0; x < 32; ++x) {
      const bool inside = x >= 4 && x < 14 && y >= 6 && y < 14;
      expect_pixel(image, x, y, inside ? red : palette::kWhite);
    }
  }
}

TEST_F(GlTest, LineOfWidthTwoCoversTwoRows) {
  Scene scene(32, 20, palette::kWhite);
  scene.add_line({5, 10}, {21, 10}, palette::kBlack, 2);  // rows 9 and 10, columns 5..20
  const Image image = renderer().render(scene);
  for (int x = 5; x < 21; ++x) {
    expect_pixel(image, x, 9, palette::kBlack);
    expect_pixel(image, x, 10, palette::kBlack);
    expect_pixel(image, x, 8, palette::kWhite);
    expect_pixel(image, x, 11, palette::kWhite);
  }
  expect_pixel(image, 4, 10, palette::kWhite);
  expect_pixel(image, 21, 10, palette::kWhite);
}

TEST_F(GlTest, AlphaBlendsOverTheBackgroundAndLaterDrawsOnTop) {
  Scene scene(16, 16, palette::kWhite);
  scene.add_rect({0, 0, 8, 16}, Rgba{255, 0, 0, 128});
  scene.add_rect({8, 0, 8, 16}, palette::kRedDoor);
  scene.add_rect({12, 0, 4, 16}, palette::kBlueDoor);
  const Image image = renderer().render(scene);
  expect_pixel(image, 3, 3, {255, 127, 127, 255}, kBlendTolerance);
  expect_pixel(image, 9, 3, palette::kRedDoor);
  expect_pixel(image, 13, 3, palette::kBlueDoor);
}

TEST_F(GlTest, TransparentBackgroundKeepsStraightAlpha) {
  Scene scene(8, 8, {0, 0, 0, 0});
  scene.add_rect({0, 0, 4, 8}, Rgba{40, 160, 220, 128});
  const Image image = renderer().render(scene);
  expect_pixel(image, 6, 4, {0, 0, 0, 0});
  expect_pixel(image, 1, 4, {40, 160, 220, 128}, 2);
  EXPECT_FALSE(image.opaque());
}

TEST_F(GlTest, ImagePrimitiveWithNearestFilteringIsExact) {
  auto checker = std::make_shared<Image>(2, 2);
  checker->set(0, 0, palette::kRedDoor);
  checker->set(1, 0, palette::kGreenDoor);
  checker->set(0, 1, palette::kBlueDoor);
  checker->set(1, 1, palette::kBlack);
  Scene scene(12, 12, palette::kWhite);
  scene.add_image(checker, {2, 2, 8, 8}, false);
  const Image image = renderer().render(scene);
  expect_pixel(image, 3, 3, palette::kRedDoor);
  expect_pixel(image, 8, 3, palette::kGreenDoor);
  expect_pixel(image, 3, 8, palette::kBlueDoor);
  expect_pixel(image, 9, 9, palette::kBlack);
  expect_pixel(image, 1, 1, palette::kWhite);
  expect_pixel(image, 10, 10, palette::kWhite);
}

TEST_F(GlTest, MarkerCentreIsFilledAndEdgesAreAntialiased) {
  Scene scene(40, 40, palette::kWhite);
  scene.add_marker({{20, 20}, MarkerShape::kCircle, 20, palette::kBlack});
  const Image image = renderer().render(scene);
  expect_pixel(image, 20, 20, palette::kBlack);
  expect_pixel(image, 20, 4, palette::kWhite);
  expect_pixel(image, 35, 20, palette::kWhite);
  if (renderer().info().samples > 1) {
    int partial = 0;
    for (int y = 0; y < 40; ++y) {
      for (int x = 0; x < 40; ++x) partial += image.at(x, y).r > 10 && image.at(x, y).r < 245;
    }
    EXPECT_GT(partial, 20) << "multisampling gives the rim intermediate coverage";
  }
}

// ---- Level 2: not blank -------------------------------------------------------

TEST_F(GlTest, SmallTextRenderIsNotBlankAndLandsInItsMeasuredBox) {
  Scene scene(80, 30, palette::kWhite, test::shared_font());
  const Rect box = scene.add_text("Hi α", {6, 21}, 14, palette::kBlack);
  const Image image = renderer().render(scene);
  Rect ink;
  const int n = inked_pixels(image, palette::kWhite, &ink);
  EXPECT_GT(n, 30);
  EXPECT_TRUE(box.inset(-1.5f).contains(ink)) << "ink " << ink.x << "," << ink.y << " " << ink.width << "x" << ink.height
                                              << " outside the measured box " << box.x << "," << box.y << " "
                                              << box.width << "x" << box.height;
}

TEST_F(GlTest, RotatedAndSubscriptedTextIsNotBlank) {
  Scene scene(40, 90, palette::kWhite, test::shared_font());
  const Rect box = scene.add_text("p_{min}", {20, 45}, 14, palette::kBlack, HAlign::kCenter, VAlign::kMiddle, 90);
  const Image image = renderer().render(scene);
  Rect ink;
  EXPECT_GT(inked_pixels(image, palette::kWhite, &ink), 20);
  EXPECT_GT(ink.height, ink.width) << "turned 90 degrees";
  EXPECT_TRUE(box.inset(-1.5f).contains(ink));
}

TEST_F(GlTest, RendersAreDeterministicAcrossSizes) {
  FigureOptions options;
  options.style.font = test::shared_font();
  options.width = 300;
  options.height = 200;
  const Scene small = line_plot_figure(demo_line_plot_data(), options);
  const Image first = renderer().render(small);
  const Image other = renderer().render(Scene(50, 70, palette::kBlack));
  EXPECT_EQ(other.width, 50);
  EXPECT_EQ(other.height, 70);
  const Image again = renderer().render(small);
  EXPECT_EQ(first.rgba, again.rgba);
  EXPECT_GT(inked_pixels(first, palette::kWhite), 2000);
}

TEST_F(GlTest, OversizedFiguresAreRejected) {
  EXPECT_THROW(renderer().render(Scene(renderer().info().max_size + 1, 10)), Error);
}

// ---- Level 3: golden images -------------------------------------------------------

void check_golden(Renderer& renderer, const Scene& scene, const std::string& name) {
  const std::filesystem::path golden = std::filesystem::path(SLGP_GOLDEN_DIR) / (name + ".png");
  const Image actual = renderer.render(scene);
  const char* update = std::getenv("SLGP_UPDATE_GOLDEN");
  if (update && std::string(update) == "1") {
    write_png(actual, golden.string());
    std::cout << "updated golden " << golden << "\n";
    return;
  }
  ASSERT_TRUE(std::filesystem::exists(golden))
      << golden << " is missing; regenerate with SLGP_UPDATE_GOLDEN=1 (see docs/RENDERER.md)";
  const Image expected = read_png(golden.string());
  const ImageDifference d = compare_images(actual, expected, test::kGoldenPixelThreshold);
  const std::string actual_path = std::string(SLGP_TEST_BINARY_DIR) + "/" + name + ".actual.png";
  const bool ok = d.same_size && d.fraction_over_threshold <= test::kGoldenMaxDifferingFraction &&
                  d.mean_channel_difference <= test::kGoldenMaxMeanDifference;
  if (!ok) write_png(actual, actual_path);
  EXPECT_TRUE(ok) << name << " differs from " << golden << ": size " << (d.same_size ? "same" : "different")
                  << ", " << 100 * d.fraction_over_threshold << "% of pixels off by more than "
                  << test::kGoldenPixelThreshold << ", mean channel difference " << d.mean_channel_difference
                  << ", max " << d.max_channel_difference << ". This render: " << actual_path
                  << " (if the change is intended, regenerate with SLGP_UPDATE_GOLDEN=1)";
}

TEST_F(GlTest, GoldenMaze) {
  FigureOptions options;
  options.style.font = test::shared_font();
  check_golden(renderer(), maze_figure(demo_maze_data(), options), "maze");
}

TEST_F(GlTest, GoldenLinePlot) {
  FigureOptions options;
  options.style.font = test::shared_font();
  check_golden(renderer(), line_plot_figure(demo_line_plot_data(), options), "line_plot");
}

// ---- Platforms and errors -------------------------------------------------------

// Issue 18: every map's figure has pixels in each of its door colours (and
// none in a door colour it lacks), and its walls' pixels span a box of the
// maze's aspect.
TEST_F(GlTest, MazeFigureOfEveryMapShowsItsDoorColoursUnstretched) {
  std::vector<maze::Maze> mazes;
  for (const std::string& name : test::kBundledMaps) mazes.push_back(test::bundled_map(name));
  mazes.push_back(test::map_with_a_purple_door());
  const std::vector<Rgba> door_colors = {palette::kGreenDoor, palette::kBlueDoor, palette::kRedDoor,
                                         palette::kYellowDoor, palette::kOtherDoors[0]};
  for (const maze::Maze& m : mazes) {
    SCOPED_TRACE(m.name() + " " + m.palette().back());
    MazeFigureData data;
    data.maze = &m;
    data.show_legend = false;
    FigureOptions options;
    options.style.font = test::shared_font();
    options.width = 520, options.height = 440;
    const Image image = renderer().render(maze_figure(data, options));
    std::vector<int> counts(door_colors.size(), 0);
    int x0 = image.width, y0 = image.height, x1 = -1, y1 = -1;
    for (int y = 0; y < image.height; ++y) {
      for (int x = 0; x < image.width; ++x) {
        const Rgba pixel = image.at(x, y);
        for (size_t c = 0; c < door_colors.size(); ++c) counts[c] += pixel == door_colors[c];
        if (pixel != palette::kWall) continue;
        x0 = std::min(x0, x), y0 = std::min(y0, y), x1 = std::max(x1, x), y1 = std::max(y1, y);
      }
    }
    for (size_t c = 0; c < door_colors.size(); ++c) {
      bool in_palette = false;
      for (int k = 0; k < static_cast<int>(m.palette().size()); ++k) {
        in_palette |= maze_door_color(m, k) == door_colors[c];
      }
      if (in_palette) {
        EXPECT_GT(counts[c], 20) << "door colour " << c;
      } else {
        EXPECT_EQ(counts[c], 0) << "door colour " << c;
      }
    }
    ASSERT_GT(x1, x0);
    const float wall_width = static_cast<float>(x1 - x0 + 1), wall_height = static_cast<float>(y1 - y0 + 1);
    EXPECT_NEAR(wall_width / wall_height, static_cast<float>(m.width()) / m.height(), 2.0f / wall_height);
  }
}

TEST_F(GlTest, EachForcedPlatformWorksOrSaysWhy) {
  for (const char* platform : {"device", "surfaceless", "default"}) {
    SCOPED_TRACE(platform);
    try {
      Renderer forced(RendererOptions{.samples = 1, .platform = platform});
      const Image image = forced.render(Scene(4, 4, palette::kRedDoor));
      expect_pixel(image, 2, 2, palette::kRedDoor);
      std::cout << platform << ": " << forced.info().platform << " | " << forced.info().gl_renderer << "\n";
    } catch (const DisplayUnavailable& e) {
      const std::string message = e.what();
      EXPECT_NE(message.find("Tried:"), std::string::npos) << message;
      EXPECT_NE(message.find("libegl-mesa0"), std::string::npos) << message;
      std::cout << platform << " unavailable here:\n" << message << "\n";
    }
  }
  // Two renderers at once share the EGL display; closing one leaves the other working.
  {
    Renderer second;
    EXPECT_EQ(second.render(Scene(2, 2, palette::kBlack)).at(1, 1), palette::kBlack);
  }
  EXPECT_EQ(renderer().render(Scene(2, 2, palette::kBlueDoor)).at(0, 0), palette::kBlueDoor);
}

TEST(RenderPlatform, UnknownPlatformIsAUserError) {
  try {
    Renderer renderer(RendererOptions{.platform = "wayland"});
    FAIL() << "expected an error";
  } catch (const DisplayUnavailable&) {
    FAIL() << "an unknown name is bad input, not a missing display";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("device, surfaceless, default"), std::string::npos) << e.what();
  }
}

// Hides every EGL vendor from glvnd, as on a machine without Mesa's or NVIDIA's EGL.
class ScopedNoEglVendor {
 public:
  ScopedNoEglVendor() { ::setenv("__EGL_VENDOR_LIBRARY_FILENAMES", "/nonexistent/egl_vendor.json", 1); }
  ~ScopedNoEglVendor() { ::unsetenv("__EGL_VENDOR_LIBRARY_FILENAMES"); }
};

TEST(RenderPlatform, WithoutEglTheErrorNamesThePlatformsAndPackages) {
  ScopedNoEglVendor no_egl;
  const auto r = test::run_slgp("render-demo --out '" + std::string(SLGP_TEST_BINARY_DIR) + "/tmp/no_egl'");
  if (r.exit_code == 0) GTEST_SKIP() << "this EGL library ignores __EGL_VENDOR_LIBRARY_FILENAMES (not glvnd)";
  EXPECT_EQ(r.exit_code, 1) << r.output;
  for (const char* needle : {"no EGL display could be opened", "EGL device platform", "Mesa surfaceless platform",
                             "default display", "EGL_", "apt-get install", "libegl-mesa0 libgl1-mesa-dri"}) {
    EXPECT_NE(r.output.find(needle), std::string::npos) << needle << " missing from:\n" << r.output;
  }
  // Nothing else depends on rendering.
  const auto env = test::run_slgp("env --json");
  EXPECT_EQ(env.exit_code, 0) << env.output;
}

// ---- slgp render-demo ---------------------------------------------------------------

TEST_F(GlTest, RenderDemoWritesOneFigureOfEachKind) {
  test::TempDir dir;
  const auto r = test::run_slgp("render-demo --out '" + dir.file("figures") + "' --json");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto j = nlohmann::json::parse(r.output);
  ASSERT_EQ(j["files"].size(), 6u);
  EXPECT_FALSE(j["renderer"]["platform"].get<std::string>().empty());
  std::vector<std::string> names;
  for (const auto& f : j["files"]) {
    names.push_back(f["name"]);
    const Image image = read_png(f["path"].get<std::string>());
    EXPECT_EQ(image.width, f["width"].get<int>());
    EXPECT_EQ(image.height, f["height"].get<int>());
    EXPECT_GT(inked_pixels(image, palette::kWhite), image.width * image.height / 50) << f["name"];
  }
  EXPECT_EQ(names, (std::vector<std::string>{"maze", "confusion_matrix", "line_plot", "bar_chart", "scatter", "heatmap"}));
  const auto text = test::run_slgp("render-demo --out '" + dir.file("again") + "'");
  ASSERT_EQ(text.exit_code, 0) << text.output;
  EXPECT_NE(text.output.find("wrote "), std::string::npos);
  EXPECT_NE(text.output.find("heatmap.png"), std::string::npos);
}

TEST_F(GlTest, RenderDemoRejectsAnUnwritableFolder) {
  test::TempDir dir;
  std::ofstream(dir.file("occupied")) << "x";
  const auto r = test::run_slgp("render-demo --out '" + dir.file("occupied") + "'");
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("cannot write PNG"), std::string::npos) << r.output;
}

}  // namespace
}  // namespace slgp
