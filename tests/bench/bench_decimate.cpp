// Decimation (issue 13): meshoptimizer's simplifier, as meshing::decimate runs it, against CGAL's
// Lindstrom-Turk edge collapse (meshing::decimate_edge_collapse, the reference), on the default
// scene's tree (scenes/default.json, node `mesh`: about 0.9M faces) to its render budget, 400000.
// The mesh comes from the scatree binary, through a cache folder beside this benchmark.
// Also rop_povray's preview budget, 150000, from the 400000-face mesh render_mesh gives it.
//   bench_decimate       timings (Google Benchmark), then a table of medians, faces and the two-way
//                        largest distance of each result to the full mesh
#include <benchmark/benchmark.h>
#include <sys/wait.h>
#include <unistd.h>

#include <CGAL/Polygon_mesh_processing/distance.h>
#include <CGAL/Simple_cartesian.h>
#include <CGAL/Surface_mesh.h>

#include <cstdio>
#include <filesystem>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include "io/mesh_files.h"
#include "meshing/decimate.h"

using namespace scatree;
namespace fs = std::filesystem;

namespace {

constexpr std::size_t kBudget = 400000;  // rop_povray's max_faces, the default scene's decimate_faces
constexpr std::size_t kPreviewBudget = 150000;  // rop_povray's preview_max_faces
constexpr double kVoxel = 0.008;         // the default scene's tubes.voxel_size

// Cooks the default scene's `mesh` node (convert_vdb, no decimation) into a PLY file, through a
// scatree cache so that later runs only copy it out.
const io::Mesh& default_tree() {
  static const io::Mesh mesh = [] {
    // Not named bench_*: tools/bench runs everything in the build folder that is.
    const fs::path folder = fs::path(SCATREE_BENCH_DIR) / "decimate-input";
    const fs::path ply = folder / "default_tree.ply";
    const std::string set_path = "tree_obj.path=" + ply.string();
    const std::string out = "OUT=" + folder.string();
    const std::string cache = (folder / "cache").string();
    const std::string graph = std::string(SCATREE_SOURCE_DIR) + "/scenes/default.json";
    std::vector<const char*> args = {SCATREE_BINARY, "run", graph.c_str(), "--node", "tree_obj", "--var", out.c_str(),
                                     "--set", set_path.c_str(), "--cache", cache.c_str(), nullptr};
    std::fprintf(stderr, "bench_decimate: cooking the default tree (once; later runs read %s)\n", cache.c_str());
    const pid_t pid = fork();
    if (pid == 0) {
      execv(SCATREE_BINARY, const_cast<char* const*>(args.data()));
      _exit(127);
    }
    int status = 0;
    waitpid(pid, &status, 0);
    if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) throw std::runtime_error("scatree could not cook the default tree");
    return io::read_mesh_file(ply);
  }();
  return mesh;
}

std::map<std::string, io::Mesh> g_results;  // the last result of each benchmark

void BM_DecimateMeshoptimizer(benchmark::State& state) {
  const io::Mesh& full = default_tree();
  for (auto _ : state) g_results["meshoptimizer"] = meshing::decimate(full, kBudget);
}

// What rop_povray decimates at quality preview: render_mesh's output, the full mesh decimated to
// kBudget (normals and UVs, which it recomputes, do not change what decimate() welds).
const io::Mesh& render_mesh() {
  static const io::Mesh mesh = meshing::decimate(default_tree(), kBudget);
  return mesh;
}

void BM_DecimateMeshoptimizerPreview(benchmark::State& state) {
  const io::Mesh& input = render_mesh();
  for (auto _ : state) g_results["meshoptimizer preview"] = meshing::decimate(input, kPreviewBudget);
}

// The cost of the ratio: the default tree to a given per cent of its faces (a hero tree's tiles go
// to a tenth and less). Below about a sixth the tree cannot go without tearing its twigs, and decimate
// spends many times longer trying.
void BM_DecimateToPercent(benchmark::State& state) {
  const io::Mesh& full = default_tree();
  const std::size_t budget = full.triangles.size() * static_cast<std::size_t>(state.range(0)) / 100;
  std::size_t faces = 0;
  for (auto _ : state) faces = meshing::decimate(full, budget).triangles.size();
  state.counters["faces_in"] = static_cast<double>(full.triangles.size());
  state.counters["faces_out"] = static_cast<double>(faces);
  state.counters["budget"] = static_cast<double>(budget);
}

void BM_DecimateCgalEdgeCollapse(benchmark::State& state) {
  const io::Mesh& full = default_tree();
  for (auto _ : state) g_results["CGAL edge collapse"] = meshing::decimate_edge_collapse(full, kBudget);
}

// Keeps each benchmark's median (or its one run) for the table.
class MedianReporter : public benchmark::ConsoleReporter {
 public:
  MedianReporter() : benchmark::ConsoleReporter(OO_Tabular) {}
  void ReportRuns(const std::vector<Run>& runs) override {
    for (const Run& run : runs) {
      const bool single = run.run_type == Run::RT_Iteration && run.repetitions <= 1;
      const bool median = run.run_type == Run::RT_Aggregate && run.aggregate_name == "median";
      if (single || median) seconds[run.run_name.function_name] = run.GetAdjustedRealTime() / 1000.0;
    }
    ConsoleReporter::ReportRuns(runs);
  }
  std::map<std::string, double> seconds;
};

using Kernel = CGAL::Simple_cartesian<double>;
using Surface = CGAL::Surface_mesh<Kernel::Point_3>;

Surface surface_of(const io::Mesh& mesh) {
  Surface surface;
  for (const Vec3f& p : mesh.positions) surface.add_vertex(Kernel::Point_3(p.x, p.y, p.z));
  for (const auto& t : mesh.triangles) {
    surface.add_face(Surface::Vertex_index(t[0]), Surface::Vertex_index(t[1]), Surface::Vertex_index(t[2]));
  }
  return surface;
}

// The largest distance from points on `from` (vertices, and a grid of a quarter voxel over edges
// and faces) to the nearest triangle of `to`, in voxels.
double max_distance(const Surface& from, const Surface& to) {
  namespace PMP = CGAL::Polygon_mesh_processing;
  return PMP::approximate_Hausdorff_distance<CGAL::Sequential_tag>(
             from, to, CGAL::parameters::use_grid_sampling(true).grid_spacing(kVoxel / 4), CGAL::parameters::default_values()) /
         kVoxel;
}

}  // namespace

// CPU is that of every thread: the machine is shared, and the wall time depends on its load.
BENCHMARK(BM_DecimateMeshoptimizer)->Unit(benchmark::kMillisecond)->UseRealTime()->MeasureProcessCPUTime()->Iterations(1);
BENCHMARK(BM_DecimateMeshoptimizerPreview)->Unit(benchmark::kMillisecond)->UseRealTime()->MeasureProcessCPUTime()->Iterations(1);
BENCHMARK(BM_DecimateToPercent)->Arg(50)->Arg(25)->Arg(12)->Unit(benchmark::kMillisecond)->UseRealTime()->MeasureProcessCPUTime()->Iterations(1);
BENCHMARK(BM_DecimateCgalEdgeCollapse)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(1);

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  MedianReporter reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  // A filter that left one of the two out: no comparison to print.
  if (!g_results.count("meshoptimizer") || !g_results.count("CGAL edge collapse")) return 0;
  const io::Mesh& full = default_tree();
  const Surface full_surface = surface_of(full);
  const double fast = reporter.seconds["BM_DecimateMeshoptimizer"], slow = reporter.seconds["BM_DecimateCgalEdgeCollapse"];
  std::printf("\ndecimation of the default tree to %zu faces (voxel %.3f; distances in voxels, sampled every quarter voxel)\n",
              kBudget, kVoxel);
  std::printf("%-22s %10s %10s %10s %10s %14s %14s %10s\n", "method", "median_s", "speed-up", "faces_in", "faces_out",
              "full->decim", "decim->full", "two_way");
  // speed_up 0 leaves the column blank: the preview has no CGAL run to compare with.
  auto row = [&](const std::string& name, double seconds, double speed_up, std::size_t faces_in) {
    const io::Mesh& result = g_results[name];
    const Surface surface = surface_of(result);
    const double there = max_distance(full_surface, surface), back = max_distance(surface, full_surface);
    std::printf("%-22s %10.3f ", name.c_str(), seconds);
    if (speed_up > 0) std::printf("%9.1fx", speed_up);
    else std::printf("%10s", "");
    std::printf(" %10zu %10zu %14.3f %14.3f %10.3f\n", faces_in, result.triangles.size(), there, back, std::max(there, back));
  };
  row("CGAL edge collapse", slow, 1.0, full.triangles.size());
  row("meshoptimizer", fast, slow / fast, full.triangles.size());
  if (g_results.count("meshoptimizer preview")) {
    std::printf("then render_mesh's %zu faces to the preview budget, %zu (distances to the full mesh)\n",
                render_mesh().triangles.size(), kPreviewBudget);
    row("meshoptimizer preview", reporter.seconds["BM_DecimateMeshoptimizerPreview"], 0, render_mesh().triangles.size());
  }
  return 0;
}
