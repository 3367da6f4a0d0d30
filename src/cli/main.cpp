// scatree: run, check, list and draw Houdini-like graph files.
#include <tbb/global_control.h>
#include <tbb/info.h>

#include <CLI/CLI.hpp>

#include <charconv>
#include <cstdio>
#include <iostream>
#include <optional>
#include <set>

#include "cli/farm.h"
#include "cli/random_batch.h"
#include "core/atomic_file.h"
#include "core/error.h"
#include "core/interrupt.h"
#include "core/log.h"
#include "houdini_like_graph/catalogue.h"
#include "houdini_like_graph/evaluator.h"
#include "houdini_like_graph/graph.h"
#include "houdini_like_graph/limits.h"
#include "houdini_like_graph/resolve.h"
#include "houdini_like_graph/suggest.h"
#include "render/image.h"
#include "studio/server.h"

namespace fs = std::filesystem;
using namespace scatree;

namespace {

struct GraphOptions {
  std::string path;
  std::vector<std::string> sets;
  std::vector<std::string> vars;
};

void add_graph_options(CLI::App& command, GraphOptions& options) {
  command.add_option("GRAPH", options.path, "graph file (scatree-graph/1 JSON)")->required();
  command.add_option("--set", options.sets, "override a parameter: node.param=value (JSON value or plain text)");
  command.add_option("--var", options.vars, "set a variable: NAME=value");
}

graph::Graph load(const GraphOptions& options) {
  graph::Graph g = graph::parse_graph_file(options.path);
  std::set<std::string> declared;
  for (auto var = g.vars.begin(); var != g.vars.end(); ++var) declared.insert(var.key());
  for (const std::string& var : options.vars) graph::apply_var(g, var);
  for (const std::string& set : options.sets) graph::apply_set(g, set);
  graph::check_graph(g);
  graph::warn_unused_vars(g, declared, options.vars);
  return g;
}

// "17" or "1-24" (negative frames allowed: "-5--1"); bounded, so no range can exhaust memory.
std::vector<int> parse_frames(const std::optional<int>& frame, const std::string& range) {
  if (frame) return {*frame};
  if (range.empty()) return {};
  const std::string where = "command line (--frames " + graph::shortened(range) + "): ";
  auto number = [&](const char* begin, const char* end, long long& value) {
    const auto [stop, error] = std::from_chars(begin, end, value);
    if (error == std::errc::result_out_of_range || (error == std::errc() && (value < -1000000000LL || value > 1000000000LL))) {
      throw GraphError(where + "frame numbers are at most 1000000000 in size");
    }
    return error == std::errc() ? stop : nullptr;
  };
  const char* begin = range.data();
  const char* end = begin + range.size();
  long long start = 0, last = 0;
  const char* after = number(begin, end, start);
  if (after == end) {
    last = start;
  } else if (!after || *after != '-' || number(after + 1, end, last) != end) {
    throw GraphError(where + "expected A-B, such as 1-24, or one frame");
  }
  if (last < start) throw GraphError(where + "the end frame is before the start");
  if (last - start >= graph::kMaxFrames) {
    throw GraphError(where + "more than " + std::to_string(graph::kMaxFrames) + " frames in one run; split the range");
  }
  std::vector<int> frames;
  for (long long f = start; f <= last; ++f) frames.push_back(static_cast<int>(f));
  return frames;
}

// Renders at once when --jobs is not given: one per --threads, or, by default, one per core and
// one more. A POV-Ray process spends about 0.6 s of each frame with no thread running, at its start
// and its end (its front end polls its back end), so two renders on two cores left a core idle for
// about 6% of the demo's frames; a third keeps both busy (tools/bench demo, two cores: 1.82-1.83
// cores used before, 1.91-1.93 after). The bytes do not depend on it.
int default_render_jobs(int threads) {
  return threads > 0 ? threads : static_cast<int>(tbb::info::default_concurrency()) + 1;
}

// The report, a farm template or a contact sheet is never written over an input.
void refuse_input(const fs::path& path, const std::string& option) {
  if (is_protected_input(path)) {
    throw GraphError("command line (" + option + " " + path.string() + "): " + path.string() +
                     " is an input of this run; inputs are never touched");
  }
  if (const std::string problem = output_problem(path); !problem.empty()) {
    throw GraphError("command line (" + option + "): refusing to write " + path.string() + ": " + problem);
  }
}

}  // namespace

int main(int argc, char** argv) {
  install_interrupt_handlers();

  CLI::App app{"scatree: procedural trees from Houdini-like graph files"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "scatree 0.1.0");
  bool quiet = false;
  app.add_flag("--quiet,-q", quiet, "print nothing but errors");

  GraphOptions run_options;
  std::optional<int> frame;
  std::string frame_range;
  std::vector<std::string> node_names;
  int threads = 0;
  std::string cache_folder;
  std::string report_path;
  CLI::App* run = app.add_subcommand("run", "cook a graph's outputs (its rop_* nodes, or --node)");
  add_graph_options(*run, run_options);
  auto* frame_option = run->add_option("--frame", frame, "cook this frame alone (the farm case)");
  run->add_option("--frames", frame_range, "cook the frames A-B (default: the graph's \"frames\")")->excludes(frame_option);
  run->add_option("--node", node_names, "cook this node instead of the rop_* nodes (repeatable)");
  run->add_option("--threads", threads, "worker threads (default: all cores)")->check(CLI::Range(1, 1024));
  int jobs = 0;
  run->add_option("--jobs", jobs,
                  "renders run at once, one POV-Ray process each (default: --threads, or all cores and one more: "
                  "a POV-Ray process idles about 0.6 s of its frame at its start and end, which the extra one fills)")->check(CLI::Range(1, 1024));
  std::string stage = "all";
  run->add_option("--stage", stage,
                  "all: cook, render and assemble sheets; cook: cook only (fill the cache); render: cook and render, no "
                  "sheets; sheets: assemble contact sheets from frames already rendered")
      ->check(CLI::IsMember({"all", "cook", "render", "sheets"}));
  run->add_option("--cache", cache_folder, "on-disk cache folder, shareable between runs and machines");
  run->add_option("--report", report_path, "write a JSON report of what each node did");
  bool force = false;
  run->add_flag("--force", force, "render frames and previews that are up to date (their scatree:scene stamp) again");
  graph::Limits limits;
  const CLI::Range budget(std::uint64_t{1}, std::uint64_t{1'000'000'000'000'000ULL}, "a whole number from 1 to 1e15");
  run->add_option("--max-voxels", limits.max_voxels, "voxel budget per grid, checked before allocating: a dense grid's box, or a tube level set's bound on its active voxels (default 1200000000: about 17 GB at a tube level set's peak, for 24 GB)")
      ->check(budget);
  run->add_option("--max-points", limits.max_points, "point budget per cloud, after merging and spawning (default 100000000)")
      ->check(budget);
  run->add_option("--max-nodes", limits.max_nodes, "skeleton node budget per growth (default 50000000)")->check(budget);
  run->add_flag("--quiet,-q", quiet, "print nothing but errors");

  GraphOptions check_options;
  CLI::App* check = app.add_subcommand("check", "parse and validate a graph without cooking it");
  add_graph_options(*check, check_options);

  std::string node_type;
  bool json_output = false;
  bool markdown_output = false;
  CLI::App* nodes = app.add_subcommand("nodes", "the node catalogue, from the registry");
  nodes->add_option("TYPE", node_type, "one node type");
  auto* json_flag = nodes->add_flag("--json", json_output, "as JSON");
  nodes->add_flag("--markdown", markdown_output, "as Markdown (docs/nodes.md)")->excludes(json_flag);

  GraphOptions dot_options;
  CLI::App* dot = app.add_subcommand("dot", "print a graph's network as Graphviz DOT");
  add_graph_options(*dot, dot_options);

  std::string contact_out;
  std::vector<std::string> contact_inputs;
  int contact_columns = 0, contact_width = 320;
  CLI::App* contact = app.add_subcommand("contact", "a PNG contact sheet of frames (.exr or .png), in the order given");
  contact->add_option("--out", contact_out, "the sheet to write (.png)")->required();
  contact->add_option("IMAGES", contact_inputs, "frames: .exr (half RGBA) or .png")->required();
  contact->add_option("--columns", contact_columns, "frames per row (default: about 1.5 times as many as rows)")->check(CLI::Range(1, 1000));
  contact->add_option("--width", contact_width, "width of each frame on the sheet, in pixels")->check(CLI::Range(8, 8192));

  cli::RandomSettings random_settings;
  std::string random_out;
  std::vector<int> random_resolution;
  CLI::App* random = app.add_subcommand("random", "a batch of random trees: graph files, previews, info files, a contact sheet");
  random->add_option("--count", random_settings.count, "trees in the batch")->check(CLI::Range(1, 100000));
  random->add_option("--seed", random_settings.seed, "the batch's seed: the same seed draws the same trees")->check(CLI::Range(0LL, 2147483647LL));
  random->add_option("--out", random_out, "the folder to write the batch into")->required();
  random->add_option("--style", random_settings.style, "clouds, self-generating or mixed")
      ->check(CLI::IsMember({"clouds", "self-generating", "mixed"}));
  random->add_option("--detail", random_settings.detail, "scales the attraction point counts (the graphs' DETAIL variable)")
      ->check(CLI::Range(0.01, 10.0));
  random->add_option("--max-redraws", random_settings.max_redraws, "redraws of a tree that stalls before reaching its clouds")
      ->check(CLI::Range(0, 100));
  random->add_option("--resolution", random_resolution, "preview width and height")->expected(2)->check(CLI::Range(16, 8192));
  std::string random_trees, random_cache, random_farm;
  int random_chunk = 4;
  bool random_summarize = false;
  random->add_option("--trees", random_trees, "draw only trees A-B of the batch (a farm task); the summary waits for --summarize");
  random->add_flag("--summarize", random_summarize, "write batch.json and contact.png from the trees already drawn in --out");
  random->add_option("--cache", random_cache, "the on-disk cache the trees cook through");
  random->add_option("--farm", random_farm, "write an Open Job Description template that draws the batch in chunks, instead of drawing it");
  random->add_option("--chunk", random_chunk, "with --farm: trees per Draw task")->check(CLI::Range(1, 100000));

  GraphOptions farm_options;
  std::string farm_out, farm_frames, farm_cache;
  int farm_chunk = 4;
  CLI::App* farm = app.add_subcommand("farm", "write an Open Job Description job template: Cook, Render in chunks, Contact");
  add_graph_options(*farm, farm_options);
  farm->add_option("--out", farm_out, "the template to write (job.yaml)")->required();
  farm->add_option("--frames", farm_frames, "default frames A-B (default: the graph's \"frames\")");
  farm->add_option("--chunk", farm_chunk, "default frames per Render task")->check(CLI::Range(1, 100000));
  farm->add_option("--cache", farm_cache, "default shared cache folder (default: $OUT/cache)");

  GraphOptions serve_options;
  studio::ServeOptions serve_settings;
  std::string serve_cache;
  CLI::App* serve = app.add_subcommand("serve", "the studio: edit, cook and save a graph in the browser (prints its URL)");
  add_graph_options(*serve, serve_options);
  serve->add_option("--port", serve_settings.port, "the port (0: any free one)")->check(CLI::Range(0, 65535));
  serve->add_option("--host", serve_settings.host, "the address to listen on (default 127.0.0.1: this machine only)");
  serve->add_option("--cache", serve_cache, "on-disk cache folder (default: a temporary folder, removed at exit)");

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : 2;
  }
  set_verbosity(quiet ? Verbosity::kQuiet : Verbosity::kNormal);

  std::unique_ptr<graph::Evaluator> evaluator;
  graph::Graph graph_for_run;
  try {
    if (*nodes) {
      if (!node_type.empty()) {
        const graph::NodeSpec* spec = graph::Registry::instance().find(node_type);
        if (!spec) {
          throw GraphError("unknown node type '" + node_type + "'" +
                           graph::did_you_mean(node_type, graph::Registry::instance().names()));
        }
        std::cout << (json_output ? graph::spec_json(*spec).dump(2) + "\n" : graph::spec_text(*spec));
      } else if (json_output) {
        std::cout << graph::catalogue_json().dump(2) << "\n";
      } else if (markdown_output) {
        std::cout << graph::catalogue_markdown();
      } else {
        std::cout << graph::catalogue_text();
      }
      return 0;
    }
    if (*dot) {
      std::cout << graph::graph_dot(load(dot_options));
      return 0;
    }
    if (*check) {
      graph::Graph g = load(check_options);
      graph::RunOptions every_node;
      every_node.every_node = true;
      graph::Evaluator plan_only(g, every_node);
      plan_only.plan();
      const bool has_output = std::any_of(g.nodes.begin(), g.nodes.end(),
                                          [](const graph::GraphNode& n) { return n.spec->is_output(); });
      if (!has_output) log_warning(check_options.path + ": no output (rop_*) nodes; `run` needs --node");
      std::cout << check_options.path << ": ok (" << g.nodes.size() << " nodes, frames "
                << plan_only.frames().front() << "-" << plan_only.frames().back() << ")\n";
      return 0;
    }

    if (*serve) {
      serve_settings.graph = serve_options.path;
      serve_settings.sets = serve_options.sets;
      serve_settings.vars = serve_options.vars;
      if (!serve_cache.empty()) serve_settings.cache_folder = fs::path(serve_cache);
      studio::serve(serve_settings);
      return 0;
    }
    if (*random) {
      random_settings.out = fs::absolute(random_out).lexically_normal();
      std::error_code ec;
      if (fs::exists(random_settings.out, ec) && !fs::is_directory(random_settings.out, ec)) {
        throw GraphError("command line (--out " + random_out + "): " + random_out + " is a file; expected a folder for the batch");
      }
      refuse_input(random_settings.out, "--out");
      if (random_resolution.size() == 2) random_settings.width = random_resolution[0], random_settings.height = random_resolution[1];
      random_settings.jobs = threads > 0 ? threads : static_cast<int>(tbb::info::default_concurrency());
      if (!random_cache.empty()) random_settings.cache = fs::absolute(random_cache).lexically_normal();
      if (!random_farm.empty()) {
        cli::RandomFarmSettings farm_settings;
        std::error_code exe_error;
        farm_settings.scatree = fs::canonical("/proc/self/exe", exe_error);
        if (exe_error) farm_settings.scatree = fs::absolute(argv[0]).lexically_normal();
        farm_settings.folder = fs::absolute(random_farm).parent_path().lexically_normal();
        farm_settings.output = random_settings.out;
        farm_settings.cache = random_settings.cache.empty() ? random_settings.out / "cache" : random_settings.cache;
        farm_settings.name = "scatree random " + random_settings.out.filename().string();
        farm_settings.count = random_settings.count;
        farm_settings.chunk = random_chunk;
        char detail[32];
        std::snprintf(detail, sizeof(detail), "%.17g", random_settings.detail);
        farm_settings.args = {"--seed", std::to_string(random_settings.seed), "--style", random_settings.style, "--detail", detail,
                              "--max-redraws", std::to_string(random_settings.max_redraws), "--resolution",
                              std::to_string(random_settings.width), std::to_string(random_settings.height)};
        const cli::FarmTemplate job = cli::random_job_template(farm_settings);
        fs::create_directories(farm_settings.folder);
        write_file_atomically(random_farm, job.yaml);
        for (const std::string& missing : job.without_default) {
          log_warning(random_farm + ": " + missing.substr(0, missing.find('=')) + " lies outside the template's folder, where Open "
                      "Job Description allows no default; submit with -p " + missing);
        }
        log_info("wrote " + random_farm + " (" + std::to_string(random_settings.count) + " trees, " + std::to_string(random_chunk) +
                 " per Draw task)");
        return 0;
      }
      if (!random_trees.empty()) {
        const std::vector<int> range = parse_frames(std::nullopt, random_trees);
        random_settings.first = range.front(), random_settings.last = range.back();
      }
      random_settings.summarize_only = random_summarize;
      const int stalled = cli::run_random_batch(random_settings);
      if (random_settings.last > 0 && !random_summarize &&
          (random_settings.first > 1 || random_settings.last < random_settings.count)) {
        std::cout << "random trees " << random_settings.first << "-" << random_settings.last << " of " << random_settings.count
                  << " in " << random_settings.out.string() << (stalled ? ", " + std::to_string(stalled) + " still stalled" : std::string())
                  << "\n";
        return 0;
      }
      std::cout << "random batch in " << random_settings.out.string() << ": " << random_settings.count << " trees"
                << (stalled ? ", " + std::to_string(stalled) + " still stalled" : std::string()) << ", contact sheet "
                << (random_settings.out / "contact.png").string() << "\n";
      return 0;
    }
    if (*contact) {
      ProtectedInputs inputs;
      for (const std::string& input : contact_inputs) inputs.add(input);
      refuse_input(contact_out, "--out");
      std::vector<render::Image> images;
      for (const std::string& input : contact_inputs) {
        const fs::path path(input);
        images.push_back(path.extension() == ".png" ? render::read_png(path) : render::read_exr(path));
      }
      render::write_png(contact_out, render::contact_sheet(images, contact_columns, contact_width));
      log_info("wrote " + contact_out + " (" + std::to_string(images.size()) + " frames)");
      return 0;
    }
    if (*farm) {
      const graph::Graph g = load(farm_options);  // checked now, so a broken graph never reaches a farm
      graph::RunOptions every_node;
      every_node.every_node = true;
      graph::Evaluator planned(g, every_node);  // resolves every parameter, and registers the inputs
      planned.plan();
      refuse_input(farm_out, "--out");
      cli::FarmSettings settings;
      std::error_code ec;
      settings.scatree = fs::read_symlink("/proc/self/exe", ec);
      if (ec) settings.scatree = fs::absolute(argv[0]).lexically_normal();
      settings.graph = fs::absolute(farm_options.path).lexically_normal();
      settings.output = g.folder / "out";
      for (const std::string& v : farm_options.vars) {
        if (v == "OUT=") throw GraphError("command line (--var OUT=): $OUT is empty; name the folder the farm writes into");
        if (v.rfind("OUT=", 0) == 0) {
          settings.output = fs::absolute(g.folder / v.substr(4)).lexically_normal();
        } else {
          settings.vars.push_back(v);
        }
      }
      settings.sets = farm_options.sets;
      settings.cache = farm_cache.empty() ? settings.output / "cache" : fs::absolute(farm_cache).lexically_normal();
      settings.name = "scatree " + settings.graph.stem().string();
      const std::vector<int> frames = parse_frames(std::nullopt, farm_frames);
      settings.frame_start = frames.empty() ? g.frame_start : frames.front();
      settings.frame_end = frames.empty() ? g.frame_end : frames.back();
      settings.chunk = farm_chunk;
      settings.folder = fs::absolute(farm_out).parent_path().lexically_normal();
      const cli::FarmTemplate job = cli::job_template(settings);
      fs::create_directories(settings.folder);
      write_file_atomically(farm_out, job.yaml);
      for (const std::string& missing : job.without_default) {
        log_warning(farm_out + ": " + missing.substr(0, missing.find('=')) + " lies outside the template's folder, where Open "
                    "Job Description allows no default; submit with -p " + missing);
      }
      log_info("wrote " + farm_out + " (frames " + std::to_string(settings.frame_start) + "-" + std::to_string(settings.frame_end) +
               ", " + std::to_string(settings.chunk) + " per Render task)");
      return 0;
    }
    graph_for_run = load(run_options);
    graph::RunOptions options;
    options.frames = parse_frames(frame, frame_range);
    // One frame outside the graph's range is more likely a typo than a wish (a farm task's frame
    // off by a chunk): --frames says so deliberately.
    if (frame && graph_for_run.has_frames && (*frame < graph_for_run.frame_start || *frame > graph_for_run.frame_end)) {
      const std::string f = std::to_string(*frame);
      throw GraphError("command line (--frame " + f + "): " + graph_for_run.display_path + " has frames " +
                       std::to_string(graph_for_run.frame_start) + "-" + std::to_string(graph_for_run.frame_end) +
                       "; to cook a frame outside them, say so with --frames " + f + "-" + f);
    }
    options.outputs = node_names;
    options.limits = limits;
    options.force = force;
    options.stage = stage == "cook" ? graph::Stage::kCook : stage == "render" ? graph::Stage::kRender
                  : stage == "sheets" ? graph::Stage::kSheets : graph::Stage::kAll;
    options.jobs = jobs > 0 ? jobs : default_render_jobs(threads);
    if (!cache_folder.empty()) options.cache_folder = fs::path(cache_folder);
    evaluator = std::make_unique<graph::Evaluator>(graph_for_run, options);
    evaluator->plan();
    if (!report_path.empty()) refuse_input(report_path, "--report");

    const int parallelism = threads > 0 ? threads : tbb::info::default_concurrency();
    tbb::global_control control(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(parallelism));
    nlohmann::json report = evaluator->run();
    report["threads"] = parallelism;
    for (const auto& entry : report["nodes"]) {
      if (entry["output"].contains("files")) {
        for (const auto& file : entry["output"]["files"]) log_info("wrote " + file.get<std::string>());
      }
    }
    if (!report_path.empty()) {
      if (const fs::path folder = fs::path(report_path).parent_path(); !folder.empty()) fs::create_directories(folder);
      write_file_atomically(report_path, report.dump(2) + "\n");
    }
    return 0;
  } catch (const Error& e) {
    log_error(e.what());
    if (evaluator && !report_path.empty() && e.kind() != ErrorKind::kGraph && output_problem(report_path).empty()) {
      try {
        const nlohmann::json report = {{"graph", fs::absolute(run_options.path).lexically_normal().string()},
                                       {"status", e.kind() == ErrorKind::kInterrupted ? "interrupted" : "failed"},
                                       {"error", e.what()},
                                       {"nodes", evaluator->entries()}};
        write_file_atomically(report_path, report.dump(2) + "\n");
      } catch (const std::exception&) {
        // The original error is the one worth reporting.
      }
    }
    return e.exit_code();
  } catch (const std::bad_alloc&) {
    log_error("out of memory");
    return 1;
  } catch (const std::exception& e) {
    log_error(std::string("internal error: ") + e.what());
    return 1;
  }
}
