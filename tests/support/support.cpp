#include "support/support.h"

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <cstring>
#include <fstream>
#include <random>
#include <sstream>
#include <stdexcept>

extern char** environ;

namespace fs = std::filesystem;

namespace scatree::test {

void ScratchTest::SetUp() {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  dir_ = fs::temp_directory_path() /
         ("scatree-test-" + std::string(info->test_suite_name()) + "-" + info->name() + "-" +
          std::to_string(::getpid()));
  fs::remove_all(dir_);
  fs::create_directories(dir_);
}

void ScratchTest::TearDown() {
  std::error_code ec;
  if (!HasFailure()) fs::remove_all(dir_, ec);
}

void write_text(const fs::path& path, const std::string& text) {
  fs::create_directories(path.parent_path());
  std::ofstream out(path, std::ios::binary);
  out << text;
  if (!out) throw std::runtime_error("cannot write " + path.string());
}

std::string read_text(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

int spawn_scatree(const std::vector<std::string>& args, const fs::path& out, const fs::path& err) {
  std::vector<std::string> argv_storage = {SCATREE_BINARY};
  argv_storage.insert(argv_storage.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& a : argv_storage) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 0, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_addopen(&actions, 1, out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_addopen(&actions, 2, err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  pid_t pid = 0;
  const int rc = posix_spawn(&pid, argv[0], &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (rc != 0) throw std::runtime_error(std::string("cannot start scatree: ") + std::strerror(rc));
  return pid;
}

int wait_for(int pid) {
  int status = 0;
  while (waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) return -1;
  }
  if (WIFEXITED(status)) return WEXITSTATUS(status);
  if (WIFSIGNALED(status)) return 128 + WTERMSIG(status);
  return -1;
}

Result run_scatree(const std::vector<std::string>& args) {
  static int counter = 0;
  const fs::path base = fs::temp_directory_path() /
                        ("scatree-run-" + std::to_string(::getpid()) + "-" + std::to_string(counter++));
  const fs::path out = base.string() + ".out", err = base.string() + ".err";
  Result result;
  result.exit_code = wait_for(spawn_scatree(args, out, err));
  result.out = read_text(out);
  result.err = read_text(err);
  fs::remove(out);
  fs::remove(err);
  return result;
}

SimpleMesh read_obj(const fs::path& path) {
  SimpleMesh mesh;
  std::ifstream in(path);
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream words(line);
    std::string tag;
    words >> tag;
    if (tag == "v") {
      std::array<double, 3> p{};
      words >> p[0] >> p[1] >> p[2];
      mesh.positions.push_back(p);
    } else if (tag == "f") {
      std::vector<long> corners;
      std::string corner;
      while (words >> corner) corners.push_back(std::stol(corner.substr(0, corner.find('/'))) - 1);
      for (std::size_t k = 1; k + 1 < corners.size(); ++k) mesh.triangles.push_back({corners[0], corners[k], corners[k + 1]});
    }
  }
  return mesh;
}

SimpleMesh read_binary_ply(const fs::path& path) {
  SimpleMesh mesh;
  std::ifstream in(path, std::ios::binary);
  std::string line;
  long vertices = 0, faces = 0;
  std::string element;
  std::vector<std::string> vertex_types;
  std::string count_type, index_type;
  std::getline(in, line);
  if (line != "ply") throw std::runtime_error("not a PLY file");
  while (std::getline(in, line)) {
    std::istringstream words(line);
    std::string tag;
    words >> tag;
    if (tag == "format" ) {
      std::string format;
      words >> format;
      if (format != "binary_little_endian") throw std::runtime_error("PLY is " + format);
    } else if (tag == "element") {
      long count;
      words >> element >> count;
      (element == "vertex" ? vertices : faces) = count;
    } else if (tag == "property" && element == "vertex") {
      std::string type;
      words >> type;
      vertex_types.push_back(type);
    } else if (tag == "property" && element == "face") {
      std::string list;
      words >> list >> count_type >> index_type;
    } else if (tag == "end_header") {
      break;
    }
  }
  auto read_scalar = [&](const std::string& type) -> double {
    if (type == "float" || type == "float32") { float v; in.read(reinterpret_cast<char*>(&v), 4); return v; }
    if (type == "double" || type == "float64") { double v; in.read(reinterpret_cast<char*>(&v), 8); return v; }
    if (type == "uchar" || type == "uint8") { unsigned char v; in.read(reinterpret_cast<char*>(&v), 1); return v; }
    if (type == "int" || type == "int32") { std::int32_t v; in.read(reinterpret_cast<char*>(&v), 4); return v; }
    if (type == "uint" || type == "uint32") { std::uint32_t v; in.read(reinterpret_cast<char*>(&v), 4); return v; }
    throw std::runtime_error("PLY type " + type);
  };
  for (long i = 0; i < vertices; ++i) {
    std::array<double, 3> p{};
    for (std::size_t k = 0; k < vertex_types.size(); ++k) {
      const double v = read_scalar(vertex_types[k]);
      if (k < 3) p[k] = v;
    }
    mesh.positions.push_back(p);
  }
  for (long i = 0; i < faces; ++i) {
    const long n = static_cast<long>(read_scalar(count_type));
    std::vector<long> corners;
    for (long k = 0; k < n; ++k) corners.push_back(static_cast<long>(read_scalar(index_type)));
    for (std::size_t k = 1; k + 1 < corners.size(); ++k) mesh.triangles.push_back({corners[0], corners[k], corners[k + 1]});
  }
  if (!in) throw std::runtime_error("truncated PLY");
  return mesh;
}

SimpleMesh read_binary_stl(const fs::path& path) {
  SimpleMesh mesh;
  std::ifstream in(path, std::ios::binary);
  char header[80];
  in.read(header, 80);
  std::uint32_t count = 0;
  in.read(reinterpret_cast<char*>(&count), 4);
  for (std::uint32_t f = 0; f < count; ++f) {
    float values[12];
    in.read(reinterpret_cast<char*>(values), sizeof(values));
    char attribute[2];
    in.read(attribute, 2);
    const long base = static_cast<long>(mesh.positions.size());
    for (int c = 0; c < 3; ++c) mesh.positions.push_back({values[3 + 3 * c], values[4 + 3 * c], values[5 + 3 * c]});
    mesh.triangles.push_back({base, base + 1, base + 2});
  }
  if (!in) throw std::runtime_error("truncated STL");
  return mesh;
}

std::vector<std::string> temporary_files(const fs::path& dir) {
  std::vector<std::string> found;
  if (!fs::exists(dir)) return found;
  for (const auto& entry : fs::recursive_directory_iterator(dir)) {
    const std::string name = entry.path().filename().string();
    if (name.find(".scatree-tmp-") != std::string::npos) found.push_back(entry.path().string());
  }
  return found;
}

double time_scale() {
  const char* text = std::getenv("SCATREE_TEST_TIME_SCALE");
  const double scale = text ? std::atof(text) : 1.0;
  return scale >= 1.0 ? scale : 1.0;
}

}  // namespace scatree::test
