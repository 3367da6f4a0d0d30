// Messages and progress on stderr. `--quiet` leaves only errors. Progress draws a bar on a
// terminal and prints plain periodic lines otherwise (farm logs).
#pragma once

#include <chrono>
#include <cstdint>
#include <mutex>
#include <string>

namespace scatree {

enum class Verbosity { kQuiet, kNormal };

void set_verbosity(Verbosity verbosity);
Verbosity verbosity();

void log_info(const std::string& message);
void log_warning(const std::string& message);
void log_error(const std::string& message);

class Progress {
 public:
  // `total` of 0 means unknown: only the count and the detail are shown.
  Progress(std::string label, std::uint64_t total);
  ~Progress();

  // Thread-safe and cheap to call often: drawing is rate-limited. Throws Interrupted after Ctrl-C.
  void update(std::uint64_t done, const std::string& detail = {});
  void finish(const std::string& detail = {});

 private:
  void draw(std::uint64_t done, const std::string& detail, bool final_line);

  std::string label_;
  std::uint64_t total_;
  bool terminal_;
  bool finished_ = false;
  bool drawn_ = false;
  std::chrono::steady_clock::time_point start_;
  std::chrono::steady_clock::time_point last_draw_;
  std::mutex mutex_;
};

}  // namespace scatree
