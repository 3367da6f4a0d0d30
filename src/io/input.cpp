#include "io/input.h"

#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <limits>

#include "core/error.h"
#include "core/regular_file.h"

namespace scatree::io {

std::string read_input_file(const std::filesystem::path& path) {
  const std::string name = path.string();
  const RegularFile file(path);
  if (const int error = file.open_error()) {
    if (error == ENOENT || error == ENOTDIR) throw RuntimeError(name + ": no such file");
    throw RuntimeError(name + ": cannot open: " + std::strerror(error));
  }
  if (!file.regular()) throw RuntimeError(name + ": not a regular file (a folder, a device or a pipe)");
  const std::uint64_t size = file.size();
  if (size > kMaxInputFileBytes) {
    throw RuntimeError(name + ": the file has " + std::to_string(size) + " bytes, more than the " +
                       std::to_string(kMaxInputFileBytes >> 20) + " MiB scatree reads from a mesh or point file");
  }
  std::string bytes(static_cast<std::size_t>(size), '\0');
  int error = 0;
  const std::size_t done = file.read_at(bytes.data(), bytes.size(), 0, error);
  if (error != 0) throw RuntimeError(name + ": cannot read: " + std::strerror(error));
  if (done < bytes.size()) throw RuntimeError(name + ": the file shrank while it was read");
  return bytes;
}

void check_text(std::string_view text, const std::string& name) {
  int line = 1;
  std::size_t line_start = 0;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (c == '\0') {
      throw RuntimeError(name + ":" + std::to_string(line) + ": a NUL byte: this is not a text file");
    }
    if (c == '\n') {
      ++line;
      line_start = i + 1;
    } else if (i - line_start >= kMaxTextLineBytes) {
      throw RuntimeError(name + ":" + std::to_string(line) + ": the line is longer than " +
                         std::to_string(kMaxTextLineBytes >> 10) + " KiB");
    }
  }
}

MemoryBuffer::MemoryBuffer(std::string_view bytes) {
  char* begin = const_cast<char*>(bytes.data());  // never written: the buffer has no put area
  setg(begin, begin, begin + bytes.size());
}

MemoryBuffer::pos_type MemoryBuffer::seekoff(off_type offset, std::ios_base::seekdir dir,
                                             std::ios_base::openmode which) {
  if (!(which & std::ios_base::in)) return pos_type(off_type(-1));
  const off_type size = egptr() - eback();
  const off_type base = dir == std::ios_base::beg ? 0 : dir == std::ios_base::cur ? gptr() - eback() : size;
  if (offset < -base || offset > size - base) return pos_type(off_type(-1));
  setg(eback(), eback() + base + offset, egptr());
  return pos_type(base + offset);
}

MemoryBuffer::pos_type MemoryBuffer::seekpos(pos_type position, std::ios_base::openmode which) {
  return seekoff(off_type(position), std::ios_base::beg, which);
}

bool TextLines::next(std::string_view& line) {
  if (rest_.empty()) return false;
  const std::size_t end = rest_.find('\n');
  line = rest_.substr(0, end);
  rest_ = end == std::string_view::npos ? std::string_view() : rest_.substr(end + 1);
  if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
  ++number_;
  return true;
}

std::string_view strip_comment(std::string_view line) { return line.substr(0, line.find('#')); }

bool next_word(std::string_view& line, std::string_view& word) {
  const std::size_t start = line.find_first_not_of(" \t\r\f\v");
  if (start == std::string_view::npos) {
    line = {};
    return false;
  }
  const std::size_t end = line.find_first_of(" \t\r\f\v", start);
  word = line.substr(start, end == std::string_view::npos ? std::string_view::npos : end - start);
  line = end == std::string_view::npos ? std::string_view() : line.substr(end);
  return true;
}

namespace {

template <class T>
bool parse_whole(std::string_view word, T& value) {
  // from_chars takes no leading '+', which some writers put before positive numbers.
  if (word.size() > 1 && word[0] == '+' && word[1] != '-') word.remove_prefix(1);
  const auto [end, error] = std::from_chars(word.data(), word.data() + word.size(), value);
  return error == std::errc() && end == word.data() + word.size();
}

}  // namespace

bool parse_number(std::string_view word, double& value) { return parse_whole(word, value); }
bool parse_integer(std::string_view word, std::int64_t& value) { return parse_whole(word, value); }
bool parse_count(std::string_view word, std::uint64_t& value) { return parse_whole(word, value); }

bool fits_float(double value) {
  return std::isfinite(value) && std::fabs(value) <= static_cast<double>(std::numeric_limits<float>::max());
}

std::string quote_word(std::string_view word) {
  constexpr std::size_t kLongest = 40;
  std::string out = "'";
  for (const char c : word.substr(0, kLongest)) out += c >= ' ' && c < 127 ? c : '?';
  return out + (word.size() > kLongest ? "...'" : "'");
}

}  // namespace scatree::io
