#include "core/log.h"

#include <unistd.h>

#include <atomic>
#include <cstdio>

#include "core/interrupt.h"

namespace scatree {
namespace {
std::atomic<Verbosity> g_verbosity{Verbosity::kNormal};
std::mutex g_output_mutex;

void emit(const char* prefix, const std::string& message) {
  std::lock_guard<std::mutex> lock(g_output_mutex);
  std::fprintf(stderr, "%s%s\n", prefix, message.c_str());
  std::fflush(stderr);
}
}  // namespace

void set_verbosity(Verbosity verbosity) { g_verbosity = verbosity; }
Verbosity verbosity() { return g_verbosity; }

void log_info(const std::string& message) {
  if (g_verbosity != Verbosity::kQuiet) emit("", message);
}
void log_warning(const std::string& message) {
  if (g_verbosity != Verbosity::kQuiet) emit("warning: ", message);
}
void log_error(const std::string& message) { emit("error: ", message); }

Progress::Progress(std::string label, std::uint64_t total)
    : label_(std::move(label)),
      total_(total),
      terminal_(::isatty(STDERR_FILENO) == 1),
      start_(std::chrono::steady_clock::now()),
      last_draw_(start_) {}

Progress::~Progress() {
  if (drawn_ && !finished_ && terminal_ && g_verbosity != Verbosity::kQuiet) {
    std::lock_guard<std::mutex> lock(g_output_mutex);
    std::fputc('\n', stderr);
  }
}

void Progress::update(std::uint64_t done, const std::string& detail) {
  throw_if_interrupted();
  if (g_verbosity == Verbosity::kQuiet) return;
  std::lock_guard<std::mutex> lock(mutex_);
  const auto now = std::chrono::steady_clock::now();
  // A terminal redraws ten times a second; a log gets a line every five seconds.
  const auto interval = terminal_ ? std::chrono::milliseconds(100) : std::chrono::milliseconds(5000);
  if (now - last_draw_ < interval) return;
  last_draw_ = now;
  draw(done, detail, false);
}

void Progress::finish(const std::string& detail) {
  if (finished_) return;
  finished_ = true;
  if (g_verbosity == Verbosity::kQuiet) return;
  std::lock_guard<std::mutex> lock(mutex_);
  // Short work that never drew a bar prints nothing more; the evaluator logs the node's time.
  if (drawn_) draw(total_, detail, true);
}

void Progress::draw(std::uint64_t done, const std::string& detail, bool final_line) {
  drawn_ = true;
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  std::string text = label_;
  if (total_ > 0) {
    const double fraction = std::min(1.0, static_cast<double>(done) / static_cast<double>(total_));
    if (terminal_) {
      constexpr int kWidth = 30;
      const int filled = static_cast<int>(fraction * kWidth);
      text += " [" + std::string(filled, '#') + std::string(kWidth - filled, '.') + "]";
    }
    char percent[16];
    std::snprintf(percent, sizeof(percent), " %3d%%", static_cast<int>(fraction * 100.0));
    text += percent;
  } else {
    text += " " + std::to_string(done);
  }
  if (!detail.empty()) text += "  " + detail;
  char elapsed[32];
  std::snprintf(elapsed, sizeof(elapsed), "  %.1fs", seconds);
  text += elapsed;
  std::lock_guard<std::mutex> lock(g_output_mutex);
  if (terminal_) {
    std::fprintf(stderr, "\r\033[K%s%s", text.c_str(), final_line ? "\n" : "");
  } else {
    std::fprintf(stderr, "%s\n", text.c_str());
  }
  std::fflush(stderr);
}

}  // namespace scatree
