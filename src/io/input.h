// Input files for the mesh and point readers: read whole within a size limit, checked as text
// where the format is text, and scanned line by line and word by word. A reader gets the bytes
// and the file's name, so every error it throws starts with the name.
#pragma once

#include <cstdint>
#include <filesystem>
#include <istream>
#include <streambuf>
#include <string>
#include <string_view>

namespace scatree::io {

// The largest mesh or point file scatree reads: 1 GiB, about 15 million triangles as OBJ or 40
// million as binary PLY. Parsing takes a few times the file's size in memory.
inline constexpr std::uint64_t kMaxInputFileBytes = std::uint64_t(1) << 30;
// The longest line a text format may have; an OBJ polygon of 100,000 corners fits.
inline constexpr std::size_t kMaxTextLineBytes = std::size_t(1) << 20;

// The bytes of a regular file of at most kMaxInputFileBytes. Throws RuntimeError naming the file
// when it is missing, not a regular file (a folder, a device, a pipe), too large or unreadable.
std::string read_input_file(const std::filesystem::path& path);

// Throws RuntimeError "name:LINE: ..." for text that cannot be a text format's: a NUL byte, or
// a line longer than kMaxTextLineBytes.
void check_text(std::string_view text, const std::string& name);

// A read-only, seekable stream over bytes that outlive it, for CGAL's stream readers.
class MemoryBuffer : public std::streambuf {
 public:
  explicit MemoryBuffer(std::string_view bytes);

 protected:
  pos_type seekoff(off_type offset, std::ios_base::seekdir dir, std::ios_base::openmode which) override;
  pos_type seekpos(pos_type position, std::ios_base::openmode which) override;
};

class MemoryStream : public std::istream {
 public:
  explicit MemoryStream(std::string_view bytes) : std::istream(nullptr), buffer_(bytes) { rdbuf(&buffer_); }

 private:
  MemoryBuffer buffer_;
};

// The lines of a text, without their line ends ("\n" or "\r\n"), numbered from 1.
class TextLines {
 public:
  explicit TextLines(std::string_view text) : rest_(text) {}
  bool next(std::string_view& line);
  int number() const { return number_; }  // of the line `next` gave last
  std::size_t bytes_left() const { return rest_.size(); }

 private:
  std::string_view rest_;
  int number_ = 0;
};

// The line up to a '#' comment.
std::string_view strip_comment(std::string_view line);
// Takes the next word (split at spaces and tabs) off the front of `line`; false when none is left.
bool next_word(std::string_view& line, std::string_view& word);
// A whole word as a number ("1", "-2.5e3", "+4"); false for anything else or a value out of range.
bool parse_number(std::string_view word, double& value);
bool parse_integer(std::string_view word, std::int64_t& value);
bool parse_count(std::string_view word, std::uint64_t& value);
// Whether a value converts to a finite float (converting a larger one is undefined behaviour).
bool fits_float(double value);
// A word for an error message: quoted, and cut short when long.
std::string quote_word(std::string_view word);

}  // namespace scatree::io
