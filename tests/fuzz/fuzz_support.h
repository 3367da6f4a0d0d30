// What every reader target checks besides the sanitizers: a reader may refuse its input only with
// a scatree::Error whose message starts with the file's name (any other exception escapes and libFuzzer
// reports it), and it prints nothing on std::cout or std::cerr (CGAL's readers used to).
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <sstream>
#include <string>
#include <string_view>

#include "core/error.h"

namespace scatree::fuzz {

inline std::string_view bytes_of(const std::uint8_t* data, std::size_t size) {
  return {reinterpret_cast<const char*>(data), size};
}

// Runs `read` on one input; aborts on an error message not starting with `name`, or on any output.
template <class Read>
void check_reader(const char* name, Read&& read) {
  static std::ostringstream captured;
  static const bool redirected = (std::cout.rdbuf(captured.rdbuf()), std::cerr.rdbuf(captured.rdbuf()), true);
  (void)redirected;
  try {
    read();
  } catch (const Error& e) {
    if (std::string_view(e.what()).rfind(name, 0) != 0) {
      std::fprintf(stderr, "the error message does not start with the file's name %s: %s\n", name, e.what());
      std::abort();
    }
  }
  if (!captured.str().empty()) {
    std::fprintf(stderr, "the reader printed: %s\n", captured.str().c_str());
    std::abort();
  }
}

}  // namespace scatree::fuzz
