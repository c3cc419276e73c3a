// The explorer's line editor and tab completion (see line_editor.h).
#include "explorer/line_editor.h"

#include <algorithm>
#include <sstream>

#include "explorer/explorer_session.h"
#include "slgp/engine/planner/planner.h"

namespace slgp::explorer {
namespace {

constexpr size_t kMaxHistory = 500;

bool is_continuation(char c) { return (static_cast<unsigned char>(c) & 0xC0) == 0x80; }

std::vector<std::string> words_of(std::string_view text) {
  std::vector<std::string> words;
  std::istringstream in{std::string(text)};
  std::string w;
  while (in >> w) words.push_back(w);
  return words;
}

}  // namespace

std::vector<std::string> completion_candidates(const ExplorerSession& session, std::string_view before_cursor) {
  std::vector<std::string> words = words_of(before_cursor);
  const bool new_word = before_cursor.empty() || before_cursor.back() == ' ';
  const std::string prefix = new_word || words.empty() ? "" : words.back();
  if (!new_word && !words.empty()) words.pop_back();
  std::vector<std::string> pool;
  if (words.empty()) {
    pool = command_names();
  } else if (words.size() == 1) {
    for (const ExplorerCommand& c : command_table()) {
      if (words[0] == c.name && c.first_argument) pool = c.first_argument(session);
    }
  } else if (words.size() == 2 && words[0] == "set") {
    const auto& table = session.params();
    if (const auto* entry = table.find(words[1])) {
      if (std::holds_alternative<bool*>(entry->field)) pool = {"true", "false"};
      if (std::holds_alternative<planner::EliteMode*>(entry->field)) pool = {"soft", "hard", "hybrid"};
    }
  }
  std::vector<std::string> out;
  for (const auto& candidate : pool) {
    if (candidate.compare(0, prefix.size(), prefix) == 0) out.push_back(candidate);
  }
  return out;
}

void LineEditor::insert(std::string_view text) {
  text_.insert(cursor_, text);
  cursor_ += text.size();
  history_index_ = history_.size();
}

void LineEditor::backspace() {
  if (cursor_ == 0) return;
  size_t begin = cursor_ - 1;
  while (begin > 0 && is_continuation(text_[begin])) --begin;
  text_.erase(begin, cursor_ - begin);
  cursor_ = begin;
}

void LineEditor::delete_forward() {
  if (cursor_ >= text_.size()) return;
  size_t end = cursor_ + 1;
  while (end < text_.size() && is_continuation(text_[end])) ++end;
  text_.erase(cursor_, end - cursor_);
}

void LineEditor::left() {
  if (cursor_ == 0) return;
  --cursor_;
  while (cursor_ > 0 && is_continuation(text_[cursor_])) --cursor_;
}

void LineEditor::right() {
  if (cursor_ >= text_.size()) return;
  ++cursor_;
  while (cursor_ < text_.size() && is_continuation(text_[cursor_])) ++cursor_;
}

void LineEditor::kill_line() {
  text_.clear();
  cursor_ = 0;
}

void LineEditor::kill_word_backward() {
  size_t begin = cursor_;
  while (begin > 0 && text_[begin - 1] == ' ') --begin;
  while (begin > 0 && text_[begin - 1] != ' ') --begin;
  text_.erase(begin, cursor_ - begin);
  cursor_ = begin;
}

void LineEditor::set_text(std::string text) {
  text_ = std::move(text);
  cursor_ = text_.size();
}

void LineEditor::history_up() {
  if (history_.empty() || history_index_ == 0) return;
  if (history_index_ == history_.size()) draft_ = text_;
  --history_index_;
  set_text(history_[history_index_]);
}

void LineEditor::history_down() {
  if (history_index_ >= history_.size()) return;
  ++history_index_;
  set_text(history_index_ == history_.size() ? draft_ : history_[history_index_]);
}

std::string LineEditor::submit() {
  std::string line = text_;
  if (line.find_first_not_of(' ') != std::string::npos && (history_.empty() || history_.back() != line)) {
    history_.push_back(line);
    if (history_.size() > kMaxHistory) history_.erase(history_.begin());
  }
  history_index_ = history_.size();
  draft_.clear();
  kill_line();
  return line;
}

std::vector<std::string> LineEditor::complete(const ExplorerSession& session) {
  const std::string before = text_.substr(0, cursor_);
  const std::vector<std::string> candidates = completion_candidates(session, before);
  if (candidates.empty()) return {};
  const size_t word_start = before.find_last_of(' ') == std::string::npos ? 0 : before.find_last_of(' ') + 1;
  const std::string typed = before.substr(word_start);
  if (candidates.size() == 1) {
    insert(candidates[0].substr(typed.size()) + " ");
    return {};
  }
  std::string common = candidates[0];
  for (const auto& c : candidates) {
    size_t k = 0;
    while (k < common.size() && k < c.size() && common[k] == c[k]) ++k;
    common.resize(k);
  }
  if (common.size() > typed.size()) insert(common.substr(typed.size()));
  return candidates;
}

}  // namespace slgp::explorer
