// Typed errors. Every error that reaches the user carries the exit code that the command line
// promises: 2 for graph and usage errors (found before anything cooks), 1 for runtime errors,
// 130 after an interrupt.
#pragma once

#include <stdexcept>
#include <string>

namespace scatree {

enum class ErrorKind { kGraph, kRuntime, kInterrupted };

class Error : public std::runtime_error {
 public:
  Error(ErrorKind kind, const std::string& message) : std::runtime_error(message), kind_(kind) {}
  ErrorKind kind() const { return kind_; }
  int exit_code() const;

 private:
  ErrorKind kind_;
};

// A malformed graph, an unknown node or parameter, a value out of range, a bad command line.
class GraphError : public Error {
 public:
  explicit GraphError(const std::string& message) : Error(ErrorKind::kGraph, message) {}
};

// Something that went wrong while cooking: a missing file, a broken mesh, a budget exceeded.
class RuntimeError : public Error {
 public:
  explicit RuntimeError(const std::string& message) : Error(ErrorKind::kRuntime, message) {}
};

// Ctrl-C (SIGINT) or SIGTERM arrived; work stopped at the next check.
class Interrupted : public Error {
 public:
  Interrupted() : Error(ErrorKind::kInterrupted, "interrupted") {}
};

// Where in a graph something happened. Empty fields are left out of the prefix, which reads
// `tree.json:14: node 'tree' (sca_grow): parameter 'segment_length': `.
struct Where {
  std::string file;
  int line = 0;
  std::string node;
  std::string type;
  std::string param;

  std::string prefix() const;
};

}  // namespace scatree
