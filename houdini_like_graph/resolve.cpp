#include "houdini_like_graph/resolve.h"

#include <muParser.h>

#include <cmath>
#include <cstdio>
#include <exception>
#include <regex>

#include "core/hash.h"
#include "core/log.h"
#include "core/text.h"
#include "houdini_like_graph/limits.h"
#include "houdini_like_graph/suggest.h"

namespace fs = std::filesystem;
using nlohmann::json;

namespace scatree::graph {
namespace {

bool is_name_start(char c) { return std::isalpha(static_cast<unsigned char>(c)) || c == '_'; }
bool is_name_char(char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '_'; }

// A variable reference at text[i] == '$': sets `name` and returns the index after it, or
// returns i + 1 with an empty name for a lone '$'.
std::size_t read_reference(const std::string& text, std::size_t i, std::string& name) {
  name.clear();
  std::size_t j = i + 1;
  if (j < text.size() && text[j] == '{') {
    const std::size_t close = text.find('}', j);
    if (close == std::string::npos) return i + 1;
    name = text.substr(j + 1, close - j - 1);
    return name.empty() ? i + 1 : close + 1;
  }
  if (j < text.size() && is_name_start(text[j])) {
    std::size_t k = j;
    while (k < text.size() && is_name_char(text[k])) ++k;
    name = text.substr(j, k - j);
    return k;
  }
  return i + 1;
}

bool parse_number(const std::string& text, double& value) {
  const json parsed = json::parse(text, nullptr, false);
  if (parsed.is_discarded() || !parsed.is_number()) return false;
  value = parsed.get<double>();
  return true;
}

// muparser callbacks: rand(x) is a deterministic hash of x in [0, 1), as in Houdini.
double rand_function(double x) {
  const std::uint64_t bits = hash64(std::string_view(reinterpret_cast<const char*>(&x), sizeof(x)));
  return static_cast<double>(bits >> 11) * (1.0 / 9007199254740992.0);
}
double fit_function(double v, double old_min, double old_max, double new_min, double new_max) {
  if (old_max == old_min) return new_min;
  const double t = std::clamp((v - old_min) / (old_max - old_min), 0.0, 1.0);
  return new_min + t * (new_max - new_min);
}
double clamp_function(double v, double low, double high) { return std::min(std::max(v, low), high); }

struct ChannelContext {
  ParamResolver* resolver;
  const void* scope;
  std::exception_ptr error;
};

}  // namespace

namespace {
void collect_references(const json& value, std::set<std::string>& out) {
  if (value.is_string()) {
    const std::string& text = value.get_ref<const std::string&>();
    for (std::size_t i = 0; i < text.size();) {
      if (text[i] != '$') {
        ++i;
      } else if (i + 1 < text.size() && text[i + 1] == '$') {
        i += 2;
      } else {
        std::string name;
        i = read_reference(text, i, name);
        if (!name.empty()) out.insert(name);
      }
    }
  } else if (value.is_structured()) {
    for (const json& item : value) collect_references(item, out);
  }
}
}  // namespace

std::set<std::string> referenced_variables(const Graph& graph) {
  std::set<std::string> out;
  for (const GraphNode& node : graph.nodes) collect_references(node.params, out);
  collect_references(graph.vars, out);
  return out;
}

void warn_unused_vars(const Graph& graph, const std::set<std::string>& declared, const std::vector<std::string>& assignments) {
  const std::set<std::string> referenced = referenced_variables(graph);
  std::vector<std::string> known(declared.begin(), declared.end());
  for (const std::string& name : referenced) {
    if (!declared.count(name)) known.push_back(name);
  }
  for (const std::string& assignment : assignments) {
    const std::string name = assignment.substr(0, assignment.find('='));
    if (declared.count(name) || referenced.count(name)) continue;
    log_warning("command line (--var " + shortened(assignment) + "): " + graph.display_path + " never uses $" + name +
                did_you_mean(name, known) + "; it has no effect");
  }
}

double channel_callback(void* context, const char* reference);

ParamResolver::ParamResolver(const Graph& graph, int frame_start, int frame_end)
    : graph_(graph), frame_start_(frame_start), frame_end_(frame_end) {}

void ParamResolver::enter(const Scope& scope, const std::string& what) {
  if (depth_ >= kMaxReferenceDepth) {
    throw GraphError(scope.where->prefix() + what + ": references nest more than " + std::to_string(kMaxReferenceDepth) +
                     " deep (ch() and $VAR inside one another)");
  }
  ++depth_;
}

namespace {
// Leaves a reference level however the resolution ends.
struct DepthGuard {
  int& depth;
  ~DepthGuard() { --depth; }
};
}  // namespace

json ParamResolver::resolve_node(const GraphNode& node, int frame) {
  json params = json::object();
  for (const ParamSpec& spec : node.spec->params) params[spec.name] = resolve_param(node, spec, frame);
  return params;
}

json ParamResolver::variable(const std::string& name, const Scope& scope, bool in_expression) {
  if (name == "F") return scope.frame;
  if (name == "FSTART") return frame_start_;
  if (name == "FEND") return frame_end_;
  if (name == "HIP") return graph_.folder.string();
  if (name == "OS") return scope.node->name;
  auto it = graph_.vars.find(name);
  if (it != graph_.vars.end()) {
    if (!it->is_string()) return *it;
    const auto key = std::make_tuple(scope.node, name, scope.frame);
    if (auto done = expanded_vars_.find(key); done != expanded_vars_.end()) {
      if (empty_variable_.empty()) empty_variable_ = done->second.second;
      return done->second.first;
    }
    if (!expanding_vars_.insert(name).second) {
      throw GraphError(scope.where->prefix() + "variable $" + name + " refers to itself");
    }
    enter(scope, "variable $" + name);
    DepthGuard guard{depth_};
    const std::string outer_empty = empty_variable_;
    empty_variable_.clear();
    std::string value = expand_in(it->get<std::string>(), scope);
    expanding_vars_.erase(name);
    expanded_vars_[key] = {value, empty_variable_};
    if (!outer_empty.empty()) empty_variable_ = outer_empty;
    return value;
  }
  long long width = 0;
  if (is_frame_padding(name, &width)) {
    if (in_expression) return scope.frame;
    if (width > 32) {
      throw GraphError(scope.where->prefix() + "$" + shortened(name) + ": frame padding is at most 32 digits ($F4 pads to 4)");
    }
    char text[64];
    std::snprintf(text, sizeof(text), "%0*d", static_cast<int>(width), scope.frame);
    return std::string(text);
  }
  if (name == "OUT") return (graph_.folder / "out").string();
  std::vector<std::string> known = {"F", "FSTART", "FEND", "HIP", "OS", "OUT", "F4"};
  for (auto var = graph_.vars.begin(); var != graph_.vars.end(); ++var) known.push_back(var.key());
  throw GraphError(scope.where->prefix() + "unknown variable $" + shortened(name) + did_you_mean(name, known));
}

std::string ParamResolver::expand(const std::string& text, const GraphNode& node, int frame,
                                  const Where& where) {
  return expand_in(text, Scope{&node, frame, &where});
}

std::string ParamResolver::expand_in(const std::string& text, const Scope& scope) {
  std::string out;
  for (std::size_t i = 0; i < text.size();) {
    if (text[i] != '$') {
      out += text[i++];
      continue;
    }
    if (i + 1 < text.size() && text[i + 1] == '$') {
      out += '$';
      i += 2;
      continue;
    }
    std::string name;
    const std::size_t next = read_reference(text, i, name);
    if (name.empty()) {
      throw GraphError(scope.where->prefix() + "a '$' that starts no variable in \"" + shortened(text) +
                       "\" (write $$ for a dollar sign)");
    }
    const json value = variable(name, scope, false);
    const std::string piece = value.is_string() ? value.get<std::string>() : format_number(value.get<double>());
    if (piece.empty() && empty_variable_.empty()) empty_variable_ = name;
    out += piece;
    if (out.size() > kMaxExpandedText) {
      throw GraphError(scope.where->prefix() + "\"" + shortened(text) + "\" expands to more than " +
                       std::to_string(kMaxExpandedText) + " bytes");
    }
    i = next;
  }
  return out;
}

double ParamResolver::evaluate(const std::string& expression, const GraphNode& node, int frame,
                               const Where& where) {
  return evaluate_in(expression, Scope{&node, frame, &where});
}

double ParamResolver::evaluate_in(const std::string& expression, const Scope& scope) {
  // $NAME references become muparser variables _v0, _v1, ... holding their numeric values.
  std::string rewritten;
  std::vector<std::string> names;
  std::vector<double> values;
  for (std::size_t i = 0; i < expression.size();) {
    if (expression[i] != '$') {
      rewritten += expression[i++];
      continue;
    }
    std::string name;
    const std::size_t next = read_reference(expression, i, name);
    if (name.empty()) {
      throw GraphError(scope.where->prefix() + "bad expression '" + shortened(expression) + "': a '$' that starts no variable");
    }
    auto found = std::find(names.begin(), names.end(), name);
    std::size_t index = static_cast<std::size_t>(found - names.begin());
    if (found == names.end()) {
      const json value = variable(name, scope, true);
      double number = 0.0;
      if (value.is_number()) {
        number = value.get<double>();
      } else if (!parse_number(value.get<std::string>(), number)) {
        throw GraphError(scope.where->prefix() + "bad expression '" + expression + "': $" + name +
                         " is the string \"" + value.get<std::string>() + "\", not a number");
      }
      names.push_back(name);
      values.push_back(number);
    }
    rewritten += "_v" + std::to_string(index);
    i = next;
  }

  ChannelContext context{this, &scope, nullptr};
  double result = 0.0;
  try {
    mu::Parser parser;
    for (std::size_t k = 0; k < values.size(); ++k) parser.DefineVar("_v" + std::to_string(k), &values[k]);
    parser.DefineFunUserData("ch", channel_callback, &context, false);
    parser.DefineFun("rand", rand_function);
    parser.DefineFun("fit", fit_function);
    parser.DefineFun("clamp", clamp_function);
    parser.SetExpr(rewritten);
    result = parser.Eval();
  } catch (const mu::Parser::exception_type& e) {
    if (context.error) std::rethrow_exception(context.error);
    std::string message = e.GetMsg();
    // Show the user's own names, not the internal ones.
    for (std::size_t k = 0; k < names.size(); ++k) {
      message = std::regex_replace(message, std::regex("\\b_v" + std::to_string(k) + "\\b"), "$$" + names[k]);
    }
    throw GraphError(scope.where->prefix() + "bad expression '" + expression + "': " + message);
  }
  if (context.error) std::rethrow_exception(context.error);
  if (!std::isfinite(result)) {
    throw GraphError(scope.where->prefix() + "expression '" + expression + "' gives " + format_number(result) +
                     ", expected a finite number");
  }
  return result;
}

double channel_callback(void* context_pointer, const char* reference) {
  auto* context = static_cast<ChannelContext*>(context_pointer);
  if (context->error) return 0.0;
  try {
    return context->resolver->channel(reference, *static_cast<const ParamResolver::Scope*>(context->scope));
  } catch (...) {
    context->error = std::current_exception();
    return 0.0;
  }
}

double ParamResolver::channel(const std::string& reference, const Scope& scope) {
  // "node/param", "param" (this node), with ".x" ".y" ".z" for a component of a vector.
  std::string node_name = scope.node->name;
  std::string param = reference;
  const auto slash = reference.find('/');
  if (slash != std::string::npos) {
    node_name = reference.substr(0, slash);
    param = reference.substr(slash + 1);
  }
  int component = -1;
  const auto dot = param.rfind('.');
  if (dot != std::string::npos) {
    const std::string suffix = param.substr(dot + 1);
    if (suffix == "x") component = 0;
    else if (suffix == "y") component = 1;
    else if (suffix == "z") component = 2;
    else throw GraphError(scope.where->prefix() + "ch(\"" + reference + "\"): expected a component .x, .y or .z");
    param = param.substr(0, dot);
  }
  const GraphNode* node = graph_.find(node_name);
  if (!node) {
    throw GraphError(scope.where->prefix() + "ch(\"" + reference + "\"): no node named '" + node_name + "'" +
                     did_you_mean(node_name, graph_.node_names()));
  }
  const NodeSpec* spec = node->spec ? node->spec : Registry::instance().find(node->type);
  const ParamSpec* target = spec ? spec->find_param(param) : nullptr;
  if (!target) {
    throw GraphError(scope.where->prefix() + "ch(\"" + reference + "\"): node '" + node_name +
                     "' has no parameter '" + param + "'" +
                     (spec ? did_you_mean(param, spec->param_names()) : std::string()));
  }
  const int components = param_components(target->type);
  if (components == 0) {
    throw GraphError(scope.where->prefix() + "ch(\"" + reference + "\"): parameter '" + param + "' is a " +
                     param_type_name(target->type) + ", not a number");
  }
  if (components > 1 && (component < 0 || component >= components)) {
    throw GraphError(scope.where->prefix() + "ch(\"" + reference + "\"): parameter '" + param + "' is a " +
                     param_type_name(target->type) + "; name a component such as \"" + node_name + "/" +
                     param + ".x\"");
  }
  if (components == 1 && component >= 0) {
    throw GraphError(scope.where->prefix() + "ch(\"" + reference + "\"): parameter '" + param + "' has no components");
  }
  const std::string key = node_name + "/" + param;
  if (!resolving_params_.insert(key).second) {
    throw GraphError(scope.where->prefix() + "ch(\"" + shortened(reference) + "\") depends on itself");
  }
  enter(scope, "ch(\"" + shortened(reference) + "\")");
  DepthGuard guard{depth_};
  const json value = resolve_param(*node, *target, scope.frame);
  resolving_params_.erase(key);
  const json& chosen = components > 1 ? value[static_cast<std::size_t>(component)] : value;
  return chosen.is_boolean() ? (chosen.get<bool>() ? 1.0 : 0.0) : chosen.get<double>();
}

double ParamResolver::scalar(const json& raw, const ParamSpec& spec, const Scope& scope, std::string* origin) {
  if (raw.is_number()) return raw.get<double>();
  std::string expression;
  if (raw.is_string()) {
    expression = raw.get<std::string>();
  } else if (raw.is_object() && raw.size() == 1 && raw.contains("expr") && raw["expr"].is_string()) {
    expression = raw["expr"].get<std::string>();
  } else {
    throw GraphError(scope.where->prefix() + "expected " + spec.range_text() + ", got " + raw.dump());
  }
  if (origin) *origin = " (from expression '" + expression + "')";
  return evaluate_in(expression, scope);
}

json ParamResolver::resolve_param(const GraphNode& node, const ParamSpec& spec, int frame) {
  const auto key = std::make_tuple(&node, spec.name, frame);
  if (auto done = resolved_.find(key); done != resolved_.end()) return done->second;
  json value = resolve_param_once(node, spec, frame);
  resolved_.emplace(key, value);
  return value;
}

json ParamResolver::resolve_param_once(const GraphNode& node, const ParamSpec& spec, int frame) {
  const Where where = graph_.where(node, spec.name);
  const Scope scope{&node, frame, &where};
  const json& raw = node.params.contains(spec.name) ? node.params[spec.name] : spec.default_value;
  const std::string expected = "expected " + spec.range_text();

  auto checked = [&](double value, const std::string& origin) -> json {
    const bool integral = spec.type == ParamType::kInt || spec.type == ParamType::kInt2;
    const std::string got = ", got " + format_number(value) + origin;
    if (integral && std::fabs(value - std::nearbyint(value)) > 1e-9 * std::max(1.0, std::fabs(value))) {
      throw GraphError(where.prefix() + expected + got);
    }
    const std::string kind = integral ? "an integer" : "a number";
    auto bound = [&](const char* op, double limit) {
      return where.prefix() + "expected " + (param_components(spec.type) > 1 ? "each component to be " : "") +
             kind + " " + op + " " + format_number(limit) + got;
    };
    if (spec.min && (spec.min_exclusive ? !(value > *spec.min) : !(value >= *spec.min))) {
      throw GraphError(bound(spec.min_exclusive ? ">" : ">=", *spec.min));
    }
    if (spec.max && (spec.max_exclusive ? !(value < *spec.max) : !(value <= *spec.max))) {
      throw GraphError(bound(spec.max_exclusive ? "<" : "<=", *spec.max));
    }
    if (integral) return static_cast<long long>(std::nearbyint(value));
    return value;
  };

  switch (spec.type) {
    case ParamType::kBool: {
      if (raw.is_boolean()) return raw;
      if (raw.is_number_integer() && (raw == 0 || raw == 1)) return raw == 1;
      if (raw.is_string() || raw.is_object()) return scalar(raw, spec, scope, nullptr) != 0.0;
      throw GraphError(where.prefix() + expected + ", got " + raw.dump());
    }
    case ParamType::kInt:
    case ParamType::kFloat: {
      std::string origin;
      const double value = scalar(raw, spec, scope, &origin);
      return checked(value, origin);
    }
    case ParamType::kInt2:
    case ParamType::kFloat2:
    case ParamType::kFloat3: {
      const std::size_t n = static_cast<std::size_t>(param_components(spec.type));
      if (!raw.is_array() || raw.size() != n) throw GraphError(where.prefix() + expected + ", got " + raw.dump());
      json out = json::array();
      for (std::size_t i = 0; i < n; ++i) {
        std::string origin;
        const double value = scalar(raw[i], spec, scope, &origin);
        out.push_back(checked(value, origin));
      }
      return out;
    }
    case ParamType::kString:
    case ParamType::kEnum:
    case ParamType::kInputFile:
    case ParamType::kOutputFile: {
      if (!raw.is_string()) throw GraphError(where.prefix() + expected + ", got " + shortened(raw.dump()));
      empty_variable_.clear();
      std::string value = expand_in(raw.get<std::string>(), scope);
      const bool is_path = spec.type == ParamType::kInputFile || spec.type == ParamType::kOutputFile;
      if (is_path && !empty_variable_.empty()) {
        throw GraphError(where.prefix() + "$" + empty_variable_ + " is empty in the path \"" + shortened(raw.get<std::string>()) +
                         "\"; a path is never written or read where an empty variable would put it");
      }
      if (is_path) {
        for (char c : value) {
          if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) {
            throw GraphError(where.prefix() + "the path \"" + shortened(raw.get<std::string>()) +
                             "\" holds a control character (such as NUL); paths are plain text");
          }
        }
      }
      if (spec.type == ParamType::kEnum &&
          std::find(spec.choices.begin(), spec.choices.end(), value) == spec.choices.end()) {
        throw GraphError(where.prefix() + expected + ", got '" + value + "'" + did_you_mean(value, spec.choices));
      }
      if (spec.type == ParamType::kInputFile || spec.type == ParamType::kOutputFile) {
        if (value.empty()) throw GraphError(where.prefix() + "expected " + spec.range_text() + ", got an empty path");
        fs::path path(value);
        // Relative paths are relative to the graph file's folder ($HIP), not the working directory:
        // a farm task runs the same graph from anywhere.
        if (path.is_relative()) path = graph_.folder / path;
        path = path.lexically_normal();
        if (!spec.extensions.empty()) {
          std::string extension = path.extension().string();
          std::transform(extension.begin(), extension.end(), extension.begin(),
                         [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
          if (std::find(spec.extensions.begin(), spec.extensions.end(), extension) == spec.extensions.end()) {
            throw GraphError(where.prefix() + expected + ", got '" + value + "'");
          }
        }
        value = path.string();
      }
      return value;
    }
  }
  return raw;
}

}  // namespace scatree::graph
