// The on-disk cache (`--cache DIR`): cooked results keyed by content hash. Entries are written
// to a temporary file and renamed, so processes on several machines sharing DIR can write the
// same entry at once; a damaged entry reads as a miss.
#pragma once

#include <filesystem>
#include <string>
#include <string_view>

#include "core/hash.h"
#include "houdini_like_graph/data.h"

namespace scatree::graph {

class DiskCache {
 public:
  explicit DiskCache(std::filesystem::path folder);
  const std::filesystem::path& folder() const { return folder_; }

  // The entry for `hash`, or null when absent or damaged (a warning says which). Only a regular
  // file is read, never a link or a device, and never more bytes than its header promises.
  DataPtr load(const Hash128& hash, DataKind kind) const;
  // Stores `data`; returns false with `problem` set when the entry cannot be written (a full or
  // read-only cache costs a later cook, never this run).
  bool store(const Hash128& hash, const Data& data, std::string* problem) const;
  std::filesystem::path entry_path(const Hash128& hash) const;

 private:
  std::filesystem::path folder_;
};

// Decodes the bytes of one cache entry written for `key` and `kind`. Returns null with `problem`
// set for anything damaged or forged: a wrong header, key or kind, a size or checksum that does
// not match, or a payload its reader refuses. Never reads past `bytes`.
DataPtr decode_cache_entry(std::string_view bytes, const Hash128& key, DataKind kind, std::string* problem);
// The bytes of an entry holding `data` under `key`.
std::string encode_cache_entry(const Hash128& key, const Data& data);

}  // namespace scatree::graph
