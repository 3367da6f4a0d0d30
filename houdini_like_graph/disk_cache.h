// The on-disk cache (`--cache DIR`): cooked results keyed by content hash. Entries are written
// to a temporary file and renamed, so processes on several machines sharing DIR can write the
// same entry at once; a damaged entry reads as a miss.
#pragma once

#include <filesystem>

#include "core/hash.h"
#include "houdini_like_graph/data.h"

namespace scatree::graph {

class DiskCache {
 public:
  explicit DiskCache(std::filesystem::path folder);
  const std::filesystem::path& folder() const { return folder_; }

  // The entry for `hash`, or null when absent or damaged (a warning says which).
  DataPtr load(const Hash128& hash, DataKind kind) const;
  void store(const Hash128& hash, const Data& data) const;
  std::filesystem::path entry_path(const Hash128& hash) const;

 private:
  std::filesystem::path folder_;
};

}  // namespace scatree::graph
