// Text utilities every layer shares: one UTF-8 decoder with one notion of
// validity (overlong forms, surrogates and code points above U+10FFFF are
// invalid), its encoder, and the optimal-string-alignment edit distance
// used for spelling correction and "did you mean" suggestions.
#pragma once

#include <cstddef>
#include <optional>
#include <string>
#include <string_view>

namespace slgp::text {

// Decodes the UTF-8 sequence at text[i] into `code_point`; returns its length
// in bytes, or 0 when the bytes there are not a valid sequence.
size_t decode_utf8_at(std::string_view text, size_t i, char32_t& code_point);

// The whole text decoded; each invalid byte becomes U+FFFD, and a sequence
// cut off by the end of the text one U+FFFD.
std::u32string decode_utf8(std::string_view text);

// The byte offset of the first invalid sequence, or nullopt when all is valid.
std::optional<size_t> find_invalid_utf8(std::string_view text);

// One code point as UTF-8 (a surrogate or a value above U+10FFFF as U+FFFD).
std::string encode_utf8(char32_t code_point);

// Optimal-string-alignment distance (insertions, deletions, substitutions,
// adjacent transpositions) of two byte strings, stopping early once it
// exceeds `limit`: the result is min(distance, limit + 1).
int edit_distance(std::string_view a, std::string_view b, int limit);

}  // namespace slgp::text
