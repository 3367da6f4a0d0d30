// Output files are written under a temporary name beside their final path and renamed into place
// only when complete: a failed or interrupted run never leaves a half-written file.
#pragma once

#include <filesystem>
#include <string>

namespace scatree {

class AtomicFile {
 public:
  // Creates the parent folder if needed. The temporary name keeps the final extension, so tools
  // that pick a format from the extension can write to it directly.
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

}  // namespace scatree
