// A file opened for reading only when it is a regular file: the one place that opens input
// files (graph files, mesh and point files, cache entries) without waiting on a named pipe or
// reading a device.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>

namespace scatree {

class RegularFile {
 public:
  // Opens non-blocking, so a named pipe is refused instead of waited on; `follow_links` false
  // also refuses a symbolic link.
  explicit RegularFile(const std::filesystem::path& path, bool follow_links = true);
  ~RegularFile();
  RegularFile(const RegularFile&) = delete;
  RegularFile& operator=(const RegularFile&) = delete;

  int open_error() const { return open_error_; }  // errno of the open, 0 when it opened
  bool regular() const { return regular_; }       // opened, and a regular file
  std::uint64_t size() const { return size_; }    // when regular()

  // Reads up to `count` bytes at `offset`, retrying interrupted reads; returns how many it read,
  // fewer at the end of the file or on an error (then `error` holds its errno, else 0).
  std::size_t read_at(char* data, std::size_t count, std::uint64_t offset, int& error) const;

 private:
  int fd_ = -1;
  int open_error_ = 0;
  bool regular_ = false;
  std::uint64_t size_ = 0;
};

}  // namespace scatree
