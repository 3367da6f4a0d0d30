// Output files are written under a temporary name beside their final path and renamed into place
// only when complete: a failed or interrupted run never leaves a half-written file.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

namespace scatree {

class AtomicFile {
 public:
  // Creates the parent folder if needed. The temporary name keeps the final extension, so tools
  // that pick a format from the extension can write to it directly, and is short, so any legal
  // final name has a legal temporary one. Throws RuntimeError when output_problem() objects.
  explicit AtomicFile(std::filesystem::path final_path);
  ~AtomicFile();  // removes the temporary file unless committed
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;

  const std::filesystem::path& temporary_path() const { return temporary_; }
  const std::filesystem::path& final_path() const { return final_; }

  // Renames the temporary file onto the final path (atomic on one file system). Throws
  // Interrupted instead if a signal has arrived, and RuntimeError if the file is missing.
  void commit();

 private:
  std::filesystem::path final_;
  std::filesystem::path temporary_;
  int slot_ = -1;
  bool committed_ = false;
};

// Writes `bytes` to `path` through an AtomicFile.
void write_file_atomically(const std::filesystem::path& path, const std::string& bytes);

// Inputs are never overwritten, however a path is spelled (symbolic links, linked folders, "..",
// hard links): files a run reads are registered and compared by device and inode, and no
// AtomicFile may replace one while they are registered.
class ProtectedInputs {
 public:
  ProtectedInputs() = default;
  ProtectedInputs(const ProtectedInputs&) = delete;
  ProtectedInputs& operator=(const ProtectedInputs&) = delete;
  ~ProtectedInputs();  // the files are no longer protected
  // Registers `path` (following links); a missing file is skipped.
  void add(const std::filesystem::path& path);

 private:
  std::vector<std::pair<std::uint64_t, std::uint64_t>> ids_;
};
// Whether `path` (following links) is a registered input.
bool is_protected_input(const std::filesystem::path& path);
// An empty string when `path` may be written; otherwise why not (a registered input, or a control
// character such as NUL in the name).
std::string output_problem(const std::filesystem::path& path);

}  // namespace scatree
