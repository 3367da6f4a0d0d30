// Length-prefixed arrays of plain values in a stream: the compact forms of the on-disk cache.
#pragma once

#include <cstdint>
#include <istream>
#include <ostream>
#include <vector>

#include "core/error.h"

namespace scatree {

template <class T>
void write_array(std::ostream& out, const std::vector<T>& values) {
  const std::uint64_t n = values.size();
  out.write(reinterpret_cast<const char*>(&n), sizeof(n));
  out.write(reinterpret_cast<const char*>(values.data()), static_cast<std::streamsize>(n * sizeof(T)));
}

// Bytes left in a seekable stream, or the largest count when it cannot tell.
inline std::uint64_t bytes_left(std::istream& in) {
  const std::istream::pos_type here = in.tellg();
  if (here == std::istream::pos_type(-1)) return ~0ULL;
  in.seekg(0, std::ios::end);
  const std::istream::pos_type end = in.tellg();
  in.seekg(here);
  return end == std::istream::pos_type(-1) || end < here ? 0 : static_cast<std::uint64_t>(end - here);
}

// Throws RuntimeError naming `what` for a truncated or implausible stream: the length prefix is
// checked against the bytes the stream holds before anything is allocated.
template <class T>
void read_array(std::istream& in, std::vector<T>& values, const char* what) {
  std::uint64_t n = 0;
  in.read(reinterpret_cast<char*>(&n), sizeof(n));
  if (!in || n > (1ULL << 36) / sizeof(T) || n > bytes_left(in) / sizeof(T)) {
    throw RuntimeError(std::string("damaged ") + what);
  }
  values.resize(n);
  in.read(reinterpret_cast<char*>(values.data()), static_cast<std::streamsize>(n * sizeof(T)));
  if (!in) throw RuntimeError(std::string("truncated ") + what);
}

}  // namespace scatree
