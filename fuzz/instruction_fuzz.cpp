// Fuzz target: the instruction analyser and matcher (language::analyze_instruction,
// Aligner::match on the bundled aligner, as `slgp match` and the explorer run
// them) and the UTF-8 handling under them (find_invalid_utf8, printable_text),
// checked against an independent UTF-8 validator (RFC 3629, Table 3-7 of the
// Unicode standard), plus edit_distance against a plain full-table version.
//
// Input: the instruction's bytes. analyze_instruction and match are
// documented never to throw on any byte string, so here even slgp::Error is
// a finding. The aligner is assets/models/lang/aligner.ckpt, or the file
// named by SLGP_FUZZ_ALIGNER.
#include <algorithm>
#include <cstdint>
#include <cstdlib>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "fuzz_util.h"
#include "slgp/engine/language/aligner.h"
#include "slgp/engine/language/instruction_text.h"

namespace {

using namespace slgp;
using language::Rejection;

// Offset of the first byte that starts an ill-formed sequence, or nullopt.
std::optional<size_t> reference_invalid_utf8(std::string_view text) {
  const auto byte = [&](size_t k) { return static_cast<uint8_t>(text[k]); };
  const auto in = [](uint8_t b, uint8_t lo, uint8_t hi) { return b >= lo && b <= hi; };
  size_t i = 0;
  while (i < text.size()) {
    const uint8_t b0 = byte(i);
    size_t length = 0;
    uint8_t lo = 0x80, hi = 0xBF;  // range of the second byte
    if (b0 <= 0x7F) {
      length = 1;
    } else if (in(b0, 0xC2, 0xDF)) {
      length = 2;
    } else if (b0 == 0xE0) {
      length = 3, lo = 0xA0;
    } else if (in(b0, 0xE1, 0xEC) || in(b0, 0xEE, 0xEF)) {
      length = 3;
    } else if (b0 == 0xED) {
      length = 3, hi = 0x9F;
    } else if (b0 == 0xF0) {
      length = 4, lo = 0x90;
    } else if (in(b0, 0xF1, 0xF3)) {
      length = 4;
    } else if (b0 == 0xF4) {
      length = 4, hi = 0x8F;
    } else {
      return i;
    }
    if (i + length > text.size()) return i;
    if (length > 1 && !in(byte(i + 1), lo, hi)) return i;
    for (size_t k = 2; k < length; ++k) {
      if (!in(byte(i + k), 0x80, 0xBF)) return i;
    }
    i += length;
  }
  return std::nullopt;
}

// True when valid UTF-8 `text` holds a C0 or C1 control character or DEL.
bool has_control_character(std::string_view text) {
  for (size_t i = 0; i < text.size(); ++i) {
    const auto b = static_cast<uint8_t>(text[i]);
    if (b < 0x20 || b == 0x7F) return true;
    if (b == 0xC2 && i + 1 < text.size() && static_cast<uint8_t>(text[i + 1]) < 0xA0) return true;  // U+0080..U+009F
  }
  return false;
}

// Optimal-string-alignment distance over the whole table, no early exit.
int reference_edit_distance(std::string_view a, std::string_view b) {
  const size_t n = a.size(), m = b.size();
  std::vector<std::vector<int>> d(n + 1, std::vector<int>(m + 1));
  for (size_t i = 0; i <= n; ++i) d[i][0] = static_cast<int>(i);
  for (size_t j = 0; j <= m; ++j) d[0][j] = static_cast<int>(j);
  for (size_t i = 1; i <= n; ++i) {
    for (size_t j = 1; j <= m; ++j) {
      const int cost = a[i - 1] == b[j - 1] ? 0 : 1;
      d[i][j] = std::min({d[i - 1][j] + 1, d[i][j - 1] + 1, d[i - 1][j - 1] + cost});
      if (i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1]) d[i][j] = std::min(d[i][j], d[i - 2][j - 2] + 1);
    }
  }
  return d[n][m];
}

language::Aligner& aligner() {
  static std::unique_ptr<language::Aligner> loaded = [] {
    const char* override_path = std::getenv("SLGP_FUZZ_ALIGNER");
    const std::string path = override_path ? override_path : SLGP_SOURCE_DIR "/assets/models/lang/aligner.ckpt";
    return std::make_unique<language::Aligner>(language::Aligner::load_file(path));
  }();
  return *loaded;
}

void check_utf8_handling(std::string_view text) {
  const std::optional<size_t> invalid = language::find_invalid_utf8(text);
  fuzz::require(invalid == reference_invalid_utf8(text), "find_invalid_utf8 agrees with the RFC 3629 validator");

  for (const size_t max_bytes : {size_t{200}, size_t{7}}) {
    const std::string shown = language::printable_text(text, max_bytes);
    fuzz::require(!reference_invalid_utf8(shown), "printable_text is valid UTF-8");
    fuzz::require(!has_control_character(shown), "printable_text has no control characters");
    fuzz::require(shown.size() <= max_bytes + 64, "printable_text stays near max_bytes");
    if (!invalid && !has_control_character(text) && text.size() <= max_bytes) {
      fuzz::require(shown == text, "printable_text leaves short printable text as it is");
    }
  }
}

void check_edit_distance(std::string_view text) {
  const size_t half = std::min<size_t>(text.size() / 2, 24);
  const std::string_view a = text.substr(0, half), b = text.substr(half, std::min<size_t>(text.size() - half, 24));
  for (const int limit : {0, 1, 2, 5}) {
    fuzz::require(language::edit_distance(a, b, limit) == std::min(reference_edit_distance(a, b), limit + 1),
                  "edit_distance equals min(full OSA distance, limit + 1)");
  }
}

void check_match(std::string_view text) {
  language::Aligner& matcher = aligner();
  const language::Analysis analysis = language::analyze_instruction(text, matcher.encoder().lexicon());
  if (text.size() <= language::TextLimits{}.max_bytes && reference_invalid_utf8(text)) {
    fuzz::require(analysis.rejection == Rejection::kInvalidUtf8, "invalid UTF-8 is rejected as such");
  }
  const language::Match match = matcher.match(text);
  fuzz::require(match.analysis.rejection == analysis.rejection, "match() analyses as analyze_instruction does");
  fuzz::require(match.accepted == (match.rejection == Rejection::kNone), "accepted exactly when not rejected");
  fuzz::require(match.accepted || !match.reason.empty(), "a rejection has a reason");
  if (match.accepted) {
    fuzz::require(match.routes.size() == (match.one_door ? 3u : 1u), "a match names 1 route (3 for one door)");
    fuzz::require(match.lateral_targets.has_value(), "a match has lateral targets");
    fuzz::require(analysis.colors.size() == (match.one_door ? 1u : 2u), "a match names 1 or 2 colours");
  }
  fuzz::require(!reference_invalid_utf8(match.instruction), "the echoed instruction is valid UTF-8");
  // `slgp match --json`; throws nlohmann::json::type_error on invalid UTF-8 strings.
  (void)language::to_json(match, matcher.maze()).dump();
  (void)language::describe_matched_routes(match, matcher.maze());
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  aligner();  // load once, before the first input
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* input, size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(input), size);
  fuzz::expect_only_product_errors(
      [&] {
        check_utf8_handling(text);
        check_edit_distance(text);
        check_match(text);
      },
      /*errors_expected=*/false);
  return 0;
}
