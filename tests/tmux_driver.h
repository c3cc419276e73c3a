// A tmux server of the test's own for driving the real TUI: start `slgp` in a
// pane, type, press keys, click, and read the screen back.
#pragma once

#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <thread>

#include <fmt/format.h>

namespace slgp::test {

inline constexpr auto kTmuxScreenTimeout = std::chrono::seconds(20);

// A tmux server of its own (its own socket), killed at the end.
class Tmux {
 public:
  explicit Tmux(std::string name = "explorer-test") : socket_(fmt::format("slgp-{}-{}", name, ::getpid())) {}
  ~Tmux() { run("kill-server"); }
  static bool available() { return std::system("command -v tmux > /dev/null 2>&1") == 0; }

  int run(const std::string& args, std::string* output = nullptr) const {
    const std::string command = fmt::format("tmux -L '{}' {} 2>&1", socket_, args);
    FILE* pipe = ::popen(command.c_str(), "r");
    if (!pipe) return -1;
    std::string text;
    char buffer[4096];
    size_t n;
    while ((n = std::fread(buffer, 1, sizeof buffer, pipe)) > 0) text.append(buffer, n);
    const int status = ::pclose(pipe);
    if (output) *output = text;
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  }
  std::string screen() const {
    std::string text;
    run("capture-pane -p -t explorer", &text);
    return text;
  }
  // Polls the screen until it shows `text` (true) or the timeout passes (false).
  bool wait_for(const std::string& text) const {
    const auto deadline = std::chrono::steady_clock::now() + kTmuxScreenTimeout;
    while (std::chrono::steady_clock::now() < deadline) {
      if (screen().find(text) != std::string::npos) return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    return false;
  }
  bool wait_for_exit() const {
    const auto deadline = std::chrono::steady_clock::now() + kTmuxScreenTimeout;
    while (std::chrono::steady_clock::now() < deadline) {
      if (run("has-session -t explorer") != 0) return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    return false;
  }
  void type(const std::string& text) const { run(fmt::format("send-keys -t explorer -l '{}'", text)); }
  void key(const std::string& name) const { run(fmt::format("send-keys -t explorer {}", name)); }
  // A mouse press of `button` (0 left, 2 right, 3: the release) at screen cell (column, row),
  // as an X10 mouse report (ESC [ M b x y, each + 32, 1-based), the way a
  // terminal sends it to an application that enabled mouse tracking.
  void click(int column, int row, int button = 0) const {
    run(fmt::format("send-keys -t explorer -H 1b 5b 4d {:02x} {:02x} {:02x}", 32 + button, 33 + column, 33 + row));
  }

 private:
  std::string socket_;
};

}  // namespace slgp::test
