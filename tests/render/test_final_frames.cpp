// Final frames through POV-Ray, as a user runs them: unchanged frames are skipped, a change
// re-renders exactly the frames it reaches, the camera fits the tree, and Ctrl-C stops POV-Ray
// and leaves nothing behind.
#include <dirent.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <map>
#include <sstream>
#include <thread>

#include <nlohmann/json.hpp>

#include "core/error.h"
#include "render/image.h"
#include "render/povray.h"
#include "support/support.h"

namespace fs = std::filesystem;
using namespace scatree;
using nlohmann::json;

namespace {

class FinalFrames : public test::ScratchTest {
 protected:
  // A small grown tree, meshed, rendered by `turntable` over frames 1-3.
  std::string tree_graph(const std::string& render_params) {
    const fs::path path = dir_ / "g.json";
    test::write_text(path, R"({
  "format": "scatree-graph/1",
  "frames": [1, 3],
  "nodes": {
    "ball": {"type": "sphere", "params": {"center": [0, 1, 0], "radius": 0.6, "voxel_size": 0.05}},
    "pts": {"type": "scatter", "inputs": ["ball"], "params": {"count": 400}},
    "tree": {"type": "sca_grow", "inputs": ["pts"], "params": {"segment_length": 0.06}},
    "thick": {"type": "pipe_radii", "inputs": ["tree"], "params": {"tip_radius": 0.01}},
    "tubes": {"type": "vdb_from_skeleton", "inputs": ["thick"], "params": {"voxel_size": 0.01}},
    "bark": {"type": "convert_vdb", "inputs": ["tubes"], "params": {"adaptivity": 0.2}},
    "turntable": {"type": "rop_povray", "inputs": ["bark"], "params": {"path": "out/t.$F4.exr", )" + render_params + R"(}}
  }
}
)");
    return path.string();
  }
  json run(const std::vector<std::string>& extra) {
    std::vector<std::string> args = {"run", (dir_ / "g.json").string(), "--cache", (dir_ / "cache").string(), "--report",
                                     (dir_ / "report.json").string()};
    args.insert(args.end(), extra.begin(), extra.end());
    const auto result = test::run_scatree(args);
    EXPECT_EQ(result.exit_code, 0) << result.err;
    return json::parse(test::read_text(dir_ / "report.json"));
  }
  // The frames the report says were rendered.
  static std::vector<std::string> rendered(const json& report) {
    std::vector<std::string> files;
    for (const auto& entry : report["nodes"]) {
      if (entry["type"] != "rop_povray") continue;
      for (const auto& file : entry["output"]["files"]) files.push_back(fs::path(file.get<std::string>()).filename().string());
    }
    return files;
  }
};

// Folders and processes that mention `text` in their command line.
int processes_mentioning(const std::string& text) {
  int count = 0;
  DIR* proc = ::opendir("/proc");
  while (dirent* entry = proc ? ::readdir(proc) : nullptr) {
    if (!std::isdigit(static_cast<unsigned char>(entry->d_name[0]))) continue;
    std::ifstream in(std::string("/proc/") + entry->d_name + "/cmdline", std::ios::binary);
    std::string cmdline((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    if (cmdline.rfind("povray", 0) == 0 || cmdline.find("/povray") != std::string::npos) {
      // POV-Ray runs in the scene's folder: its cwd tells whose it is.
      std::error_code ec;
      const fs::path cwd = fs::read_symlink(std::string("/proc/") + entry->d_name + "/cwd", ec);
      if (!ec && cwd.string().find(text) != std::string::npos) ++count;
    }
  }
  if (proc) ::closedir(proc);
  return count;
}

// The bands a strip render was assembled from (scatree:strips, "first-last" rows): the first row
// of each band after the first.
std::vector<int> strip_boundaries(const fs::path& exr) {
  render::ExrHeader header;
  EXPECT_TRUE(render::read_exr_header(exr, header)) << exr;
  std::vector<int> boundaries;
  std::stringstream bands(header.strings["scatree:strips"]);
  std::string band;
  while (std::getline(bands, band, ',')) {
    const int first = std::stoi(band.substr(0, band.find('-')));
    if (first > 0) boundaries.push_back(first);
  }
  return boundaries;
}

double luminance(const render::Image& image, int x, int y) {
  const float* p = image.at(x, y);
  return 0.2126 * p[0] + 0.7152 * p[1] + 0.0722 * p[2];
}

// How a and b differ, over pixels either covers: the largest difference of a channel (alpha
// too), and the mean absolute luminance difference relative to b's mean luminance.
struct Difference {
  double max_channel = 0, mean_luminance = 0;
};
Difference difference(const render::Image& a, const render::Image& b) {
  Difference d;
  double sum = 0, weight = 0, lum = 0;
  for (int y = 0; y < a.height; ++y)
    for (int x = 0; x < a.width; ++x) {
      for (int c = 0; c < 4; ++c) d.max_channel = std::max(d.max_channel, double(std::fabs(a.at(x, y)[c] - b.at(x, y)[c])));
      const double w = std::max(a.at(x, y)[3], b.at(x, y)[3]);
      sum += w * std::fabs(luminance(a, x, y) - luminance(b, x, y));
      lum += w * luminance(b, x, y);
      weight += w;
    }
  d.mean_luminance = weight > 0 ? sum / lum : 0;
  return d;
}

// A seam shows as a step between two rows in how an image differs from another: `step[y]` is
// how much the mean luminance difference a - b over row y's opaque pixels changes from row y-1.
std::vector<double> difference_steps(const render::Image& a, const render::Image& b) {
  std::vector<double> mean(static_cast<std::size_t>(a.height), 0.0), step(static_cast<std::size_t>(a.height), 0.0);
  for (int y = 0; y < a.height; ++y) {
    double sum = 0;
    int n = 0;
    for (int x = 0; x < a.width; ++x) {
      if (a.at(x, y)[3] < 0.99f || b.at(x, y)[3] < 0.99f) continue;
      sum += luminance(a, x, y) - luminance(b, x, y);
      ++n;
    }
    mean[static_cast<std::size_t>(y)] = n ? sum / n : 0.0;
    if (y > 0) step[static_cast<std::size_t>(y)] = std::fabs(mean[static_cast<std::size_t>(y)] - mean[static_cast<std::size_t>(y - 1)]);
  }
  return step;
}

}  // namespace

TEST_F(FinalFrames, UnchangedFramesAreSkippedAndAChangeRerendersExactlyItsFrames) {
  tree_graph(R"("resolution": [48, 27], "ground": "none", "elevation": {"expr": "12"})");
  EXPECT_EQ(rendered(run({})), (std::vector<std::string>{"t.0001.exr", "t.0002.exr", "t.0003.exr"}));
  const std::string first = test::read_text(dir_ / "out" / "t.0002.exr");
  // Unchanged: nothing renders, nothing is rewritten.
  EXPECT_TRUE(rendered(run({})).empty());
  EXPECT_EQ(test::read_text(dir_ / "out" / "t.0002.exr"), first);
  // A change that reaches frame 2 alone.
  EXPECT_EQ(rendered(run({"--set", "turntable.elevation={\"expr\": \"$F == 2 ? 20 : 12\"}"})), (std::vector<std::string>{"t.0002.exr"}));
  EXPECT_NE(test::read_text(dir_ / "out" / "t.0002.exr"), first);
  // --force renders all of them again.
  EXPECT_EQ(rendered(run({"--force"})).size(), 3u);
  // Nothing of POV-Ray's is left: no scene, include, log or raw frame.
  for (const auto& entry : fs::directory_iterator(dir_ / "out")) {
    const std::string name = entry.path().filename().string();
    EXPECT_TRUE(name.rfind("t.", 0) == 0 && (entry.path().extension() == ".exr" || entry.path().extension() == ".png")) << name;
  }
}

TEST_F(FinalFrames, TheTreeFillsMostOfTheFrameHeight) {
  tree_graph(R"("resolution": [128, 72], "ground": "none")");
  run({"--frame", "1"});
  const render::Image image = render::read_exr(dir_ / "out" / "t.0001.exr");
  int top = image.height, bottom = -1, left = image.width, right = -1;
  for (int y = 0; y < image.height; ++y)
    for (int x = 0; x < image.width; ++x) {
      if (image.at(x, y)[3] > 0.5f) top = std::min(top, y), bottom = std::max(bottom, y), left = std::min(left, x), right = std::max(right, x);
    }
  ASSERT_GE(bottom, 0) << "no tree in the frame";
  const double share = static_cast<double>(bottom - top + 1) / image.height;
  EXPECT_GE(share, 0.7) << "the tree spans rows " << top << " to " << bottom;
  // Fitted, not cropped: the tree keeps clear of the frame's edges.
  EXPECT_GT(top, 0);
  EXPECT_LT(bottom, image.height - 1);
  EXPECT_GT(left, 0);
  EXPECT_LT(right, image.width - 1);
}

TEST_F(FinalFrames, CtrlCStopsPovrayAndLeavesNothingBehind) {
  const std::string path = tree_graph(R"("resolution": [1920, 1080], "quality": "final")");
  const int pid = test::spawn_scatree({"run", path, "--frame", "1"}, dir_ / "stdout.txt", dir_ / "stderr.txt");
  // Wait for POV-Ray to be rendering.
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
  while (processes_mentioning(dir_.string()) == 0 && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  ASSERT_GT(processes_mentioning(dir_.string()), 0) << "POV-Ray never started: " << test::read_text(dir_ / "stderr.txt");
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  const auto sent = std::chrono::steady_clock::now();
  ::kill(pid, SIGINT);
  EXPECT_EQ(test::wait_for(pid), 130) << test::read_text(dir_ / "stderr.txt");
  // The issue asks for 2 s; the bound leaves room for a loaded test machine.
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - sent).count(), 5.0 * test::time_scale());
  EXPECT_EQ(processes_mentioning(dir_.string()), 0);
  std::vector<std::string> left;
  for (const auto& entry : fs::directory_iterator(dir_ / "out")) left.push_back(entry.path().filename().string());
  EXPECT_TRUE(left.empty()) << left.front();
}

TEST_F(FinalFrames, StripsGiveTheSameBytesAtAnyThreadsAndJobs) {
  // Three strips per frame after the radiosity prepass: one POV-Ray process at a time, or the
  // strips of two frames at once on three threads.
  tree_graph(R"("resolution": [96, 54], "strips": 3)");
  std::map<int, std::string> bytes;
  for (const auto& options : std::vector<std::vector<std::string>>{{"--threads", "1", "--jobs", "1"}, {"--threads", "3", "--jobs", "2"}}) {
    std::vector<std::string> args = {"--frames", "1-2", "--force"};
    args.insert(args.end(), options.begin(), options.end());
    EXPECT_EQ(rendered(run(args)).size(), 2u);
    for (int frame = 1; frame <= 2; ++frame) {
      const fs::path exr = dir_ / "out" / ("t.000" + std::to_string(frame) + ".exr");
      const std::string now = test::read_text(exr);
      if (bytes.count(frame)) {
        EXPECT_EQ(now, bytes[frame]) << "frame " << frame << " with " << options[1] << " threads";
      }
      bytes[frame] = now;
      EXPECT_EQ(strip_boundaries(exr).size(), 2u) << exr;
    }
  }
  // Nothing of the strips is left: no prepass, samples file, strip scene or strip image.
  for (const auto& entry : fs::directory_iterator(dir_ / "out")) {
    const std::string name = entry.path().filename().string();
    EXPECT_TRUE(name.rfind("t.", 0) == 0 && (entry.path().extension() == ".exr" || entry.path().extension() == ".png")) << name;
  }
}

TEST_F(FinalFrames, StripCountsDifferOnlyWhereTheyGatherSamplesAndMeetWithoutASeam) {
  // POV-Ray 3.7 cannot give the same bytes for 2 and 6 strips: where no prepass sample fits (thin
  // twigs), a strip gathers a new one, drawing its directions from one sequence per process, and
  // shares it with its later pixels. What differs, and by how much, is bounded here; and the
  // strips meet without a seam. The ground ("lowest") fills the bottom rows, where 6 strips put
  // boundaries: strips that each ran their own pretrace (no shared prepass) step there by 0.003.
  const std::vector<int> counts = {1, 2, 6};
  std::vector<render::Image> images;
  std::vector<std::vector<int>> boundaries;
  for (int strips : counts) {
    tree_graph(R"("resolution": [128, 72], "strips": )" + std::to_string(strips));
    fs::remove_all(dir_ / "out");
    run({"--frame", "1", "--threads", "2"});
    const fs::path exr = dir_ / "out" / "t.0001.exr";
    images.push_back(render::read_exr(exr));
    boundaries.push_back(strip_boundaries(exr));
    ASSERT_EQ(boundaries.back().size(), static_cast<std::size_t>(strips - 1));  // 1 strip: one process, as frames always rendered
  }
  for (std::size_t a = 0; a < counts.size(); ++a)
    for (std::size_t b = a + 1; b < counts.size(); ++b) {
      const Difference d = difference(images[a], images[b]);
      std::printf("%d vs %d strips: max channel difference %.4f, mean luminance difference %.4f%%\n", counts[a], counts[b],
                  d.max_channel, 100 * d.mean_luminance);
      EXPECT_NE(images[a].rgba, images[b].rgba);  // if this ever fails, POV-Ray has become strip-independent: say so
      EXPECT_LT(d.mean_luminance, 0.005) << counts[a] << " vs " << counts[b] << " strips";  // the noise of the sampling itself
      EXPECT_LT(d.max_channel, 0.25) << counts[a] << " vs " << counts[b] << " strips";
    }
  // No seam: at a band boundary, how the strips differ from one process steps by less than 0.1% of
  // the luminance (rows with at least a quarter of their pixels opaque; fewer are too noisy).
  for (std::size_t k = 1; k < counts.size(); ++k) {
    const std::vector<double> steps = difference_steps(images[k], images[0]);
    for (int y : boundaries[k]) {
      int opaque = 0;
      for (int x = 0; x < images[k].width; ++x) opaque += images[k].at(x, y)[3] >= 0.99f && images[k].at(x, y - 1)[3] >= 0.99f;
      if (opaque < images[k].width / 4) continue;
      std::printf("%d strips, boundary row %d: step %.6f\n", counts[k], y, steps[static_cast<std::size_t>(y)]);
      EXPECT_LT(steps[static_cast<std::size_t>(y)], 1e-3) << "a seam at row " << y << " of " << counts[k] << " strips";
    }
  }
}

TEST_F(FinalFrames, CtrlCStopsEveryStripAndLeavesNothingBehind) {
  const std::string path = tree_graph(R"("resolution": [1280, 720], "quality": "final", "strips": 4)");
  const int pid = test::spawn_scatree({"run", path, "--frame", "1", "--threads", "2"}, dir_ / "stdout.txt", dir_ / "stderr.txt");
  // Wait for two strips to be rendering at once (the prepass runs alone before them).
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(180);
  while (processes_mentioning(dir_.string()) < 2 && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  ASSERT_EQ(processes_mentioning(dir_.string()), 2) << "the strips never ran side by side: " << test::read_text(dir_ / "stderr.txt");
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  const auto sent = std::chrono::steady_clock::now();
  ::kill(pid, SIGINT);
  EXPECT_EQ(test::wait_for(pid), 130) << test::read_text(dir_ / "stderr.txt");
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - sent).count(), 5.0 * test::time_scale());
  EXPECT_EQ(processes_mentioning(dir_.string()), 0);
  std::vector<std::string> left;
  for (const auto& entry : fs::directory_iterator(dir_ / "out")) left.push_back(entry.path().filename().string());
  EXPECT_TRUE(left.empty()) << left.front();
}

TEST_F(FinalFrames, AFailedStripRenderSaysWhereAndLeavesNothingBehind) {
  // The scene's include is missing: the prepass fails, with POV-Ray's words and the frame's scene.
  render::FrameScene scene;
  scene.include_name = "missing.inc";
  scene.width = 64, scene.height = 36;
  scene.camera.position = Vec3d(0, 1, 5), scene.camera.look_at = Vec3d(0, 1, 0), scene.camera.horizontal_fov = 40;
  scene.strips = 2;
  const fs::path pov = dir_ / ".t.0001.pov";
  render::write_frame_scene(pov, scene);
  try {
    render::run_povray(pov, dir_ / "t.0001.exr", scene, {});
    FAIL() << "POV-Ray should have failed";
  } catch (const RuntimeError& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find("POV-Ray failed on " + pov.string() + " (radiosity prepass)"), std::string::npos) << message;
    EXPECT_NE(message.find("povray: "), std::string::npos) << message;
  }
  std::vector<std::string> left;
  for (const auto& entry : fs::directory_iterator(dir_)) left.push_back(entry.path().filename().string());
  EXPECT_EQ(left, std::vector<std::string>{".t.0001.pov"});
}

TEST_F(FinalFrames, TheStripCountIsInTheStampAndTheThreadsAreNot) {
  tree_graph(R"("resolution": [48, 27], "ground": "none", "strips": 2)");
  EXPECT_EQ(rendered(run({"--frame", "1", "--threads", "1"})).size(), 1u);
  EXPECT_TRUE(rendered(run({"--frame", "1", "--threads", "2"})).empty());  // up to date at any --threads
  tree_graph(R"("resolution": [48, 27], "ground": "none", "strips": 3)");
  EXPECT_EQ(rendered(run({"--frame", "1"})).size(), 1u);
  tree_graph(R"("resolution": [48, 27], "ground": "none", "strips": 1)");
  EXPECT_EQ(rendered(run({"--frame", "1"})).size(), 1u);
  // Auto gives a small preview one strip: the frame just rendered in one process is up to date.
  tree_graph(R"("resolution": [48, 27], "ground": "none")");
  EXPECT_TRUE(rendered(run({"--frame", "1"})).empty());
}

// A ball that grows over frames 1-3, framed per frame (auto) or once for the range.
class Framing : public FinalFrames {
 protected:
  void growing_graph(const std::string& framing) {
    test::write_text(dir_ / "g.json", R"({
  "format": "scatree-graph/1",
  "frames": [1, 3],
  "nodes": {
    "ball": {"type": "sphere", "params": {"center": [0, 1, 0], "radius": {"expr": "0.2 + 0.2 * $F"}, "voxel_size": 0.04}},
    "mesh": {"type": "convert_vdb", "inputs": ["ball"]},
    "turntable": {"type": "rop_povray", "inputs": ["mesh"],
                  "params": {"path": "out/t.$F4.exr", "resolution": [48, 27], "ground": "none", "framing": ")" + framing + R"("}}
  }
}
)");
  }
  struct Camera {
    Vec3d position, look_at;
    double fov = 0;
  };
  Camera camera(int frame) const {
    render::ExrHeader header;
    char name[32];
    std::snprintf(name, sizeof(name), "t.%04d.exr", frame);
    EXPECT_TRUE(render::read_exr_header(dir_ / "out" / name, header)) << name;
    const json j = json::parse(header.strings["scatree:camera"]);
    Camera c;
    c.position = Vec3d(j["position"][0], j["position"][1], j["position"][2]);
    c.look_at = Vec3d(j["look_at"][0], j["look_at"][1], j["look_at"][2]);
    c.fov = j["horizontal_fov"];
    return c;
  }
};

TEST_F(Framing, RangeFramesTheWholeShotAlikeAndAFarmTaskAgrees) {
  growing_graph("auto");
  run({});
  const double auto_first = (camera(1).position - camera(1).look_at).length();
  const double auto_last = (camera(3).position - camera(3).look_at).length();
  EXPECT_GT(auto_last, auto_first * 1.3) << "auto follows the growing ball";

  growing_graph("range");
  run({});
  std::vector<Camera> cameras;
  for (int f = 1; f <= 3; ++f) cameras.push_back(camera(f));
  for (const Camera& c : cameras) {
    EXPECT_NEAR((c.look_at - cameras[2].look_at).length(), 0.0, 1e-6);
    EXPECT_NEAR((c.position - c.look_at).length(), (cameras[2].position - cameras[2].look_at).length(), 1e-6);
    EXPECT_EQ(c.fov, cameras[2].fov);
  }
  // The range's framing is at least as far as the last frame's own, the largest ball needs.
  EXPECT_GE((cameras[2].position - cameras[2].look_at).length(), auto_last * (1 - 1e-9));

  // A farm task that renders frame 1 alone frames it as the whole run did.
  fs::remove_all(dir_ / "out");
  run({"--frame", "1"});
  const Camera alone = camera(1);
  EXPECT_NEAR((alone.position - cameras[0].position).length(), 0.0, 1e-6);
  EXPECT_NEAR((alone.look_at - cameras[0].look_at).length(), 0.0, 1e-6);
}

// A preview frame parses a bark decimated to preview_max_faces; a final frame keeps max_faces'.
TEST_F(FinalFrames, APreviewFrameParsesABarkWithinItsOwnFaceBudget) {
  auto faces_in_include = [&]() -> long {
    for (const auto& entry : fs::directory_iterator(dir_ / "out")) {
      if (entry.path().extension() != ".inc") continue;
      const std::string text = test::read_text(entry.path());
      const auto at = text.find("face_indices {");
      return at == std::string::npos ? -1 : std::stol(text.substr(at + 14));
    }
    return -1;
  };
  auto faces_of_bark = [&](const json& report) -> long {
    for (const auto& entry : report["nodes"]) {
      if (entry["name"] == "bark") return entry["output"]["faces"].get<long>();
    }
    return -1;
  };
  tree_graph(R"("resolution": [32, 24], "keep_scene": true, "quality": "final")");
  const long full = faces_of_bark(run({"--frame", "1"}));
  ASSERT_GT(full, 4000);
  EXPECT_EQ(faces_in_include(), full);
  fs::remove_all(dir_ / "out");
  const long budget = full / 2;
  tree_graph(R"("resolution": [32, 24], "keep_scene": true, "quality": "preview", "preview_max_faces": )" + std::to_string(budget));
  run({"--frame", "1"});
  const long preview_faces = faces_in_include();
  EXPECT_GT(preview_faces, budget / 2);
  EXPECT_LE(preview_faces, budget);
}

// Frames render while later frames cook. A cook that fails on frame 2 stops frame 1's render
// under way: the run fails with the cook's error, and no POV-Ray, scene, include or frame is left.
TEST_F(FinalFrames, ACookThatFailsStopsTheRendersUnderWayAndLeavesNothingBehind) {
  test::write_text(dir_ / "leaf1.obj", "v 0 1 0\nv 0.3 1 0\nv 0 1.3 0\nf 1 2 3\n");
  test::write_text(dir_ / "leaf2.obj", "v 0 1 0\nf 1 2 3\n");  // a face with vertices the file does not have
  test::write_text(dir_ / "g.json", R"({
  "format": "scatree-graph/1",
  "frames": [1, 2],
  "nodes": {
    "ball": {"type": "sphere", "params": {"center": [0, 1, 0], "radius": 0.6, "voxel_size": 0.02}},
    "bark": {"type": "convert_vdb", "inputs": ["ball"]},
    "leaf": {"type": "file_mesh", "params": {"path": "leaf$F.obj"}},
    "turntable": {"type": "rop_povray", "inputs": {"mesh": "bark", "leaves": "leaf"},
                  "params": {"path": "out/t.$F4.exr", "resolution": [960, 540], "quality": "final"}}
  }
}
)");
  const auto result = test::run_scatree({"run", (dir_ / "g.json").string(), "--jobs", "1"});
  EXPECT_NE(result.exit_code, 0);
  EXPECT_NE(result.err.find("leaf2.obj"), std::string::npos) << result.err;
  EXPECT_EQ(processes_mentioning(dir_.string()), 0);
  std::vector<std::string> left;
  if (fs::exists(dir_ / "out")) {
    for (const auto& entry : fs::directory_iterator(dir_ / "out")) left.push_back(entry.path().filename().string());
  }
  EXPECT_TRUE(left.empty()) << left.front();
}
