#include "houdini_like_graph/limits.h"

#include <cctype>

namespace scatree::graph {
namespace {
bool is_letter(char c) { return std::isalpha(static_cast<unsigned char>(c)) || c == '_'; }
bool is_digit(char c) { return c >= '0' && c <= '9'; }
}  // namespace

bool is_valid_name(std::string_view name) {
  if (name.empty() || name.size() > kMaxNameLength || !is_letter(name[0])) return false;
  for (char c : name) {
    if (!is_letter(c) && !is_digit(c)) return false;
  }
  return true;
}

bool is_frame_padding(std::string_view name, long long* width) {
  if (name.size() < 2 || name[0] != 'F') return false;
  long long value = 0;
  for (std::size_t i = 1; i < name.size(); ++i) {
    if (!is_digit(name[i])) return false;
    if (value < 1000000) value = value * 10 + (name[i] - '0');
  }
  if (width) *width = value;
  return true;
}

std::string shortened(const std::string& text, std::size_t keep) {
  std::string out;
  for (std::size_t i = 0; i < text.size() && i < keep; ++i) {
    const auto c = static_cast<unsigned char>(text[i]);
    if (c < 0x20 || c == 0x7f) {
      static const char* kHex = "0123456789abcdef";
      out += "\\x";
      out += kHex[c >> 4];
      out += kHex[c & 15];
    } else {
      out += text[i];
    }
  }
  if (text.size() > keep) out += "... (" + std::to_string(text.size()) + " bytes)";
  return out;
}

}  // namespace scatree::graph
