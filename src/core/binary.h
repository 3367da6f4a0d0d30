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

// Throws RuntimeError naming `what` for a truncated or implausible stream.
template <class T>
void read_array(std::istream& in, std::vector<T>& values, const char* what) {
  std::uint64_t n = 0;
  in.read(reinterpret_cast<char*>(&n), sizeof(n));
  if (!in || n > (1ULL << 36) / sizeof(T)) throw RuntimeError(std::string("damaged ") + what);
  values.resize(n);
  in.read(reinterpret_cast<char*>(values.data()), static_cast<std::streamsize>(n * sizeof(T)));
  if (!in) throw RuntimeError(std::string("truncated ") + what);
}

}  // namespace scatree
