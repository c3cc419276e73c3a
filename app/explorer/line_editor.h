// The explorer's command line without a terminal: text and cursor (UTF-8,
// moved by code points), editing keys, history with up/down, and tab
// completion of command names and their arguments (parameter names after
// `set`, methods after `method`, figure kinds after `export`, ...). The TUI
// maps keys to these calls; tests drive them directly.
#pragma once

#include <string>
#include <string_view>
#include <vector>

namespace slgp::explorer {

class ExplorerSession;

// Candidates for the word being typed at the end of `before_cursor`.
std::vector<std::string> completion_candidates(const ExplorerSession& session, std::string_view before_cursor);

class LineEditor {
 public:
  const std::string& text() const { return text_; }
  size_t cursor() const { return cursor_; }  // byte offset

  void insert(std::string_view text);
  void backspace();
  void delete_forward();
  void left();
  void right();
  void home() { cursor_ = 0; }
  void end() { cursor_ = text_.size(); }
  void kill_to_end() { text_.resize(cursor_); }
  void kill_line();
  void kill_word_backward();
  void set_text(std::string text);

  void history_up();
  void history_down();
  // Returns the line, adds it to the history (unless empty or a repeat) and clears the editor.
  std::string submit();
  const std::vector<std::string>& history() const { return history_; }

  // Completes the word before the cursor: the unique candidate (plus a
  // space), or their common prefix. Returns every candidate when several match
  // (for the front end to show), empty otherwise.
  std::vector<std::string> complete(const ExplorerSession& session);

 private:
  std::string text_;
  size_t cursor_ = 0;
  std::vector<std::string> history_;
  size_t history_index_ = 0;  // == history_.size(): editing a new line
  std::string draft_;         // the new line while browsing the history
};

}  // namespace slgp::explorer
