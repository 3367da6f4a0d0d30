// What a graph may hold: names, file size, nesting, frames, expanded text. Every cap is checked
// where the value is read, with a message naming the file and line, so no input, however large or
// deep, can exhaust the stack, the memory or the clock before it is refused.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>

namespace scatree::graph {

inline constexpr std::size_t kMaxNameLength = 255;              // node and variable names, in bytes
inline constexpr std::size_t kMaxGraphFileBytes = 64u << 20;     // a graph file, in bytes
inline constexpr int kMaxJsonDepth = 64;                         // nested objects and lists
inline constexpr long long kMaxFrames = 100000;                  // frames in one run
inline constexpr std::size_t kMaxInstances = 4'000'000;          // node x frame instances in one run
inline constexpr std::size_t kMaxExpandedText = 1u << 16;        // a string after $VARS, in bytes
inline constexpr int kMaxReferenceDepth = 100;                   // nested ch() and $VAR references

// Letters, digits and '_', not starting with a digit, at most kMaxNameLength bytes.
bool is_valid_name(std::string_view name);
// "F4" -> true, width 4 (frame padding). Width above 32 is refused by the caller.
bool is_frame_padding(std::string_view name, long long* width);
// `text` cut to `keep` bytes with "..." and its full length, for messages about huge values;
// control bytes are shown as \xNN, so a NUL cannot cut a message short.
std::string shortened(const std::string& text, std::size_t keep = 80);

}  // namespace scatree::graph
