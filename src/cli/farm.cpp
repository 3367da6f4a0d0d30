// The one translation unit that writes YAML (yaml-cpp's emitter).
#include "cli/farm.h"

#include <yaml-cpp/yaml.h>

namespace scatree::cli {
namespace {

void path_parameter(YAML::Emitter& out, const std::filesystem::path& folder, const std::string& name, const std::string& object,
                    const std::string& flow, const std::filesystem::path& path, const std::string& description,
                    std::vector<std::string>& without_default) {
  out << YAML::BeginMap << YAML::Key << "name" << YAML::Value << name << YAML::Key << "type" << YAML::Value << "PATH"
      << YAML::Key << "objectType" << YAML::Value << object << YAML::Key << "dataFlow" << YAML::Value << flow;
  // Open Job Description joins a default to the template's folder and refuses one that walks out of it.
  const std::filesystem::path relative = path.lexically_relative(folder);
  if (!relative.empty() && *relative.begin() != "..") {
    out << YAML::Key << "default" << YAML::Value << relative.string();
  } else {
    without_default.push_back(name + "=" + path.string());
  }
  out << YAML::Key << "description" << YAML::Value << description << YAML::EndMap;
}

// A step's script, up to its argument list (open: the caller adds the arguments and closes it).
void begin_command(YAML::Emitter& out) {
  out << YAML::Key << "script" << YAML::Value << YAML::BeginMap << YAML::Key << "actions" << YAML::Value << YAML::BeginMap
      << YAML::Key << "onRun" << YAML::Value << YAML::BeginMap << YAML::Key << "command" << YAML::Value << "{{Param.Scatree}}"
      << YAML::Key << "args" << YAML::Value << YAML::BeginSeq;
}
void end_command(YAML::Emitter& out) { out << YAML::EndSeq << YAML::EndMap << YAML::EndMap << YAML::EndMap; }

void scatree_parameter(YAML::Emitter& out, const std::filesystem::path& scatree) {
  out << YAML::BeginMap << YAML::Key << "name" << YAML::Value << "Scatree" << YAML::Key << "type" << YAML::Value << "STRING"
      << YAML::Key << "default" << YAML::Value << scatree.string() << YAML::Key << "description" << YAML::Value
      << "the scatree program as every worker runs it: a path, or scatree when it is on the workers' PATH" << YAML::EndMap;
}

// One step's command: scatree run GRAPH --stage STAGE --frames FRAMES, with the shared options.
void run_action(YAML::Emitter& out, const FarmSettings& s, const std::string& stage, const std::string& frames,
                const std::string& report) {
  begin_command(out);
  out << "run" << "{{Param.Graph}}" << "--stage" << stage << "--frames"
      << frames << "--cache" << "{{Param.Cache}}" << "--var" << "OUT={{Param.Output}}" << "--jobs" << "{{Param.Jobs}}"
      << "--report" << report;
  for (const auto& v : s.vars) out << "--var" << v;
  for (const auto& v : s.sets) out << "--set" << v;
  end_command(out);
}

}  // namespace

FarmTemplate job_template(const FarmSettings& s) {
  FarmTemplate result;
  YAML::Emitter out;
  out.SetIndent(2);
  out << YAML::Comment("Written by `scatree farm`. Check it with `openjd check`, run it with `openjd run` or submit it to any\n"
                       "Open Job Description farm (docs/farm.md). Every path below must be the same on every worker.");
  out << YAML::BeginMap;
  out << YAML::Key << "specificationVersion" << YAML::Value << "jobtemplate-2023-09";
  out << YAML::Key << "extensions" << YAML::Value << YAML::Flow << YAML::BeginSeq << "TASK_CHUNKING" << YAML::EndSeq;
  out << YAML::Key << "name" << YAML::Value << s.name;
  out << YAML::Key << "description" << YAML::Value
      << "scatree " + s.graph.string() + ": Cook fills the shared cache, Render renders chunks of frames from it, Contact "
                                          "assembles the contact sheets.";

  out << YAML::Key << "parameterDefinitions" << YAML::Value << YAML::BeginSeq;
  scatree_parameter(out, s.scatree);
  path_parameter(out, s.folder, "Graph", "FILE", "IN", s.graph, "the graph file", result.without_default);
  path_parameter(out, s.folder, "Output", "DIRECTORY", "OUT", s.output, "where the frames, sheets and reports go ($OUT)",
                 result.without_default);
  path_parameter(out, s.folder, "Cache", "DIRECTORY", "INOUT", s.cache,
                 "scatree's on-disk cache: one folder every worker reads and writes (a shared file system)",
                 result.without_default);
  out << YAML::BeginMap << YAML::Key << "name" << YAML::Value << "Frames" << YAML::Key << "type" << YAML::Value << "STRING"
      << YAML::Key << "default" << YAML::Value << std::to_string(s.frame_start) + "-" + std::to_string(s.frame_end)
      << YAML::Key << "description" << YAML::Value << "the frames to render, A-B" << YAML::Key << "minLength"
      << YAML::Value << 1 << YAML::EndMap;
  out << YAML::BeginMap << YAML::Key << "name" << YAML::Value << "ChunkSize" << YAML::Key << "type" << YAML::Value << "INT"
      << YAML::Key << "default" << YAML::Value << s.chunk << YAML::Key << "minValue" << YAML::Value << 1 << YAML::Key
      << "description" << YAML::Value << "frames per Render task" << YAML::EndMap;
  out << YAML::BeginMap << YAML::Key << "name" << YAML::Value << "Jobs" << YAML::Key << "type" << YAML::Value << "INT"
      << YAML::Key << "default" << YAML::Value << 1 << YAML::Key << "minValue" << YAML::Value << 1 << YAML::Key
      << "description" << YAML::Value << "POV-Ray processes a Render task runs at once (scatree --jobs)" << YAML::EndMap;
  out << YAML::EndSeq;

  out << YAML::Key << "steps" << YAML::Value << YAML::BeginSeq;
  // Cook: every frame's geometry into the cache (a static tree cooks once for all of them).
  out << YAML::BeginMap << YAML::Key << "name" << YAML::Value << "Cook";
  run_action(out, s, "cook", "{{Param.Frames}}", "{{Param.Output}}/reports/cook.json");
  out << YAML::EndMap;
  // Render: chunks of contiguous frames; each task renders only its own.
  out << YAML::BeginMap << YAML::Key << "name" << YAML::Value << "Render";
  out << YAML::Key << "dependencies" << YAML::Value << YAML::BeginSeq << YAML::BeginMap << YAML::Key << "dependsOn"
      << YAML::Value << "Cook" << YAML::EndMap << YAML::EndSeq;
  out << YAML::Key << "parameterSpace" << YAML::Value << YAML::BeginMap << YAML::Key << "taskParameterDefinitions"
      << YAML::Value << YAML::BeginSeq << YAML::BeginMap << YAML::Key << "name" << YAML::Value << "Frame" << YAML::Key
      << "type" << YAML::Value << "CHUNK[INT]" << YAML::Key << "range" << YAML::Value << "{{Param.Frames}}" << YAML::Key
      << "chunks" << YAML::Value << YAML::BeginMap << YAML::Key << "defaultTaskCount" << YAML::Value << "{{Param.ChunkSize}}"
      << YAML::Key << "rangeConstraint" << YAML::Value << "CONTIGUOUS" << YAML::EndMap << YAML::EndMap << YAML::EndSeq
      << YAML::EndMap;
  run_action(out, s, "render", "{{Task.Param.Frame}}", "{{Param.Output}}/reports/render.{{Task.Param.Frame}}.json");
  out << YAML::EndMap;
  // Contact: the sheets, from the frames on disk.
  out << YAML::BeginMap << YAML::Key << "name" << YAML::Value << "Contact";
  out << YAML::Key << "dependencies" << YAML::Value << YAML::BeginSeq << YAML::BeginMap << YAML::Key << "dependsOn"
      << YAML::Value << "Render" << YAML::EndMap << YAML::EndSeq;
  run_action(out, s, "sheets", "{{Param.Frames}}", "{{Param.Output}}/reports/contact.json");
  out << YAML::EndMap;
  out << YAML::EndSeq << YAML::EndMap;
  result.yaml = std::string(out.c_str()) + "\n";
  return result;
}

FarmTemplate random_job_template(const RandomFarmSettings& s) {
  FarmTemplate result;
  YAML::Emitter out;
  out.SetIndent(2);
  out << YAML::Comment("Written by `scatree random --farm`. Check it with `openjd check`, run it with `openjd run` or submit it to\n"
                       "any Open Job Description farm (docs/farm.md). Every path below must be the same on every worker.");
  out << YAML::BeginMap;
  out << YAML::Key << "specificationVersion" << YAML::Value << "jobtemplate-2023-09";
  out << YAML::Key << "extensions" << YAML::Value << YAML::Flow << YAML::BeginSeq << "TASK_CHUNKING" << YAML::EndSeq;
  out << YAML::Key << "name" << YAML::Value << s.name;
  out << YAML::Key << "description" << YAML::Value
      << "scatree random: Draw draws and cooks " + std::to_string(s.count) +
             " random trees in chunks into the output folder, Summary writes batch.json and contact.png.";
  out << YAML::Key << "parameterDefinitions" << YAML::Value << YAML::BeginSeq;
  scatree_parameter(out, s.scatree);
  path_parameter(out, s.folder, "Output", "DIRECTORY", "OUT", s.output, "the batch's folder: graphs, previews, info files",
                 result.without_default);
  path_parameter(out, s.folder, "Cache", "DIRECTORY", "INOUT", s.cache,
                 "scatree's on-disk cache: one folder every worker reads and writes (a shared file system)", result.without_default);
  out << YAML::BeginMap << YAML::Key << "name" << YAML::Value << "ChunkSize" << YAML::Key << "type" << YAML::Value << "INT"
      << YAML::Key << "default" << YAML::Value << s.chunk << YAML::Key << "minValue" << YAML::Value << 1 << YAML::Key
      << "description" << YAML::Value << "trees per Draw task" << YAML::EndMap;
  out << YAML::EndSeq;

  auto batch_args = [&] {
    // Quoted: Open Job Description wants every argument a string, and YAML reads 6 as a number.
    out << "random" << "--count" << YAML::DoubleQuoted << std::to_string(s.count) << "--out" << "{{Param.Output}}" << "--cache"
        << "{{Param.Cache}}";
    for (const auto& a : s.args) out << YAML::DoubleQuoted << a;
  };
  out << YAML::Key << "steps" << YAML::Value << YAML::BeginSeq;
  out << YAML::BeginMap << YAML::Key << "name" << YAML::Value << "Draw";
  out << YAML::Key << "parameterSpace" << YAML::Value << YAML::BeginMap << YAML::Key << "taskParameterDefinitions"
      << YAML::Value << YAML::BeginSeq << YAML::BeginMap << YAML::Key << "name" << YAML::Value << "Trees" << YAML::Key
      << "type" << YAML::Value << "CHUNK[INT]" << YAML::Key << "range" << YAML::Value << "1-" + std::to_string(s.count)
      << YAML::Key << "chunks" << YAML::Value << YAML::BeginMap << YAML::Key << "defaultTaskCount" << YAML::Value
      << "{{Param.ChunkSize}}" << YAML::Key << "rangeConstraint" << YAML::Value << "CONTIGUOUS" << YAML::EndMap << YAML::EndMap
      << YAML::EndSeq << YAML::EndMap;
  begin_command(out);
  batch_args();
  out << "--trees" << "{{Task.Param.Trees}}";
  end_command(out);
  out << YAML::EndMap;
  out << YAML::BeginMap << YAML::Key << "name" << YAML::Value << "Summary";
  out << YAML::Key << "dependencies" << YAML::Value << YAML::BeginSeq << YAML::BeginMap << YAML::Key << "dependsOn"
      << YAML::Value << "Draw" << YAML::EndMap << YAML::EndSeq;
  begin_command(out);
  batch_args();
  out << "--summarize";
  end_command(out);
  out << YAML::EndMap;
  out << YAML::EndSeq << YAML::EndMap;
  result.yaml = std::string(out.c_str()) + "\n";
  return result;
}

}  // namespace scatree::cli
