// `scatree farm`: an Open Job Description job template (jobtemplate-2023-09) that runs one graph
// on a render farm in three steps: Cook fills the shared cache, Render renders chunks of frames
// (cache hits: no tree regrows), Contact assembles the contact sheets.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace scatree::cli {

// Paths are absolute here; the template's defaults are written relative to `folder` (the
// template's own folder), as Open Job Description requires: a farm joins them to wherever the
// template is, so a project folder moved as a whole still works.
struct FarmSettings {
  std::filesystem::path folder;   // where the template is written
  std::filesystem::path scatree;  // the executable every worker runs
  std::filesystem::path graph;    // absolute
  std::filesystem::path output;   // $OUT default, absolute
  std::filesystem::path cache;    // the shared cache default, absolute
  std::string name;               // the job's name
  int frame_start = 1, frame_end = 1;
  int chunk = 4;                  // frames per Render task
  std::vector<std::string> sets;  // --set NODE.PARAM=VALUE, passed to every step
  std::vector<std::string> vars;  // --var NAME=VALUE, passed to every step
};

struct FarmTemplate {
  std::string yaml;
  // NAME=VALUE for each path parameter that has no default because it lies outside the
  // template's folder: give them at submission (openjd run -p NAME=VALUE).
  std::vector<std::string> without_default;
};

FarmTemplate job_template(const FarmSettings& settings);

// `scatree random --farm`: a job whose Draw step draws and cooks the batch's trees in chunks (each
// task `scatree random --trees A-B`, through the shared cache, into the shared output folder), and
// whose Summary step writes batch.json and contact.png from them (`--summarize`).
struct RandomFarmSettings {
  std::filesystem::path folder;   // where the template is written
  std::filesystem::path scatree;  // the executable every worker runs
  std::filesystem::path output;   // the batch's folder, absolute
  std::filesystem::path cache;    // the shared cache, absolute
  std::string name;
  int count = 8;
  int chunk = 4;                  // trees per Draw task
  std::vector<std::string> args;  // the batch's own options (--seed, --style, --detail, ...), for every step
};

FarmTemplate random_job_template(const RandomFarmSettings& settings);

}  // namespace scatree::cli
