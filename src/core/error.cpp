#include "core/error.h"

namespace scatree {

int Error::exit_code() const {
  switch (kind_) {
    case ErrorKind::kGraph: return 2;
    case ErrorKind::kRuntime: return 1;
    case ErrorKind::kInterrupted: return 130;
  }
  return 1;
}

std::string Where::prefix() const {
  std::string out;
  if (!file.empty()) {
    out += file;
    if (line > 0) out += ":" + std::to_string(line);
    out += ": ";
  }
  if (!node.empty()) {
    out += "node '" + node + "'";
    if (!type.empty()) out += " (" + type + ")";
    out += ": ";
  }
  if (!param.empty()) out += "parameter '" + param + "': ";
  return out;
}

}  // namespace scatree
