#include "io/usd_stage.h"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <fstream>
#include <functional>
#include <memory>
#include <ostream>
#include <sstream>

#include "core/atomic_file.h"
#include "core/error.h"
#include "io/text_chunks.h"

namespace scatree::io {
namespace {

// USDA text into one string: numbers through std::to_chars (the shortest form that reads back
// to the same float), arrays on one line each.
class Usda {
 public:
  Usda() = default;
  explicit Usda(std::string& target) : text_(&target) {}
  Usda(const Usda&) = delete;
  Usda& operator=(const Usda&) = delete;
  void raw(std::string_view s) { *text_ += s; }
  void indent(int level) { text_->append(static_cast<std::size_t>(4 * level), ' '); }
  void number(double v) { append_number(*text_, static_cast<float>(v)); }
  void integer(long long v) { append_number(*text_, v); }
  template <class... T>
  void tuple(T... values) {
    *text_ += '(';
    bool first = true;
    ((*text_ += first ? "" : ", ", number(values), first = false), ...);
    *text_ += ')';
  }
  std::string& text() { return *text_; }
  // With a sink, the text so far goes to it, and big values straight after, rather than being
  // gathered whole: a hero tree's stage is gigabytes.
  void sink(std::ostream* out) { sink_ = out; }
  void big(const std::string& value) {
    if (!sink_) {
      *text_ += value;
      return;
    }
    flush();
    sink_->write(value.data(), static_cast<std::streamsize>(value.size()));
  }
  void flush() {
    if (!sink_) return;
    sink_->write(text_->data(), static_cast<std::streamsize>(text_->size()));
    text_->clear();
  }

 private:
  std::string own_;
  std::string* text_ = &own_;
  std::ostream* sink_ = nullptr;
};

// One attribute of a prim at one time: its type, name, interpolation (or none) and value text,
// made when it is written (so that only one attribute's text is held at a time).
struct Attr {
  std::string type, name, interpolation;
  std::function<std::string()> value;
};
std::function<std::string()> text_value(std::string text) {
  return [text = std::move(text)] { return text; };
}
using Attrs = std::vector<Attr>;

// Value text of an array: [each(0), each(1), ...], formatted on every core.
template <class F>
std::string array_text(std::size_t count, F each) {
  std::string out = "[";
  chunked_text(0, count, [&](std::string& t, std::size_t i) {
    if (i) t += ", ";
    Usda u(t);
    each(u, i);
  }, [&](const std::string& t) { out += t; });
  out += ']';
  return out;
}

// The same, made when the attribute is written: `each` keeps references to the data (or owns it).
template <class F>
std::function<std::string()> array_value(std::size_t count, F each) {
  return [count, each = std::move(each)] { return array_text(count, each); };
}

std::string extent_text(const Vec3d& lo, const Vec3d& hi) {
  Usda u;
  u.raw("["), u.tuple(lo.x, lo.y, lo.z), u.raw(", "), u.tuple(hi.x, hi.y, hi.z), u.raw("]");
  return std::move(u.text());
}

Attrs mesh_attrs(const Mesh& m) {
  Attrs a;
  Vec3d lo(0.0), hi(0.0);
  bounds_of(m.positions, lo, hi);
  a.push_back({"float3[]", "extent", "", text_value(extent_text(lo, hi))});
  a.push_back({"int[]", "faceVertexCounts", "", array_value(m.triangles.size(), [](Usda& u, std::size_t) { u.raw("3"); })});
  a.push_back({"int[]", "faceVertexIndices", "",
               array_value(m.triangles.size() * 3, [&m](Usda& u, std::size_t i) { u.integer(m.triangles[i / 3][i % 3]); })});
  if (!m.normals.empty()) {
    a.push_back({"normal3f[]", "normals", "vertex", array_value(m.normals.size(), [&m](Usda& u, std::size_t i) {
                   u.tuple(m.normals[i].x, m.normals[i].y, m.normals[i].z);
                 })});
  }
  a.push_back({"point3f[]", "points", "", array_value(m.positions.size(), [&m](Usda& u, std::size_t i) {
                 u.tuple(m.positions[i].x, m.positions[i].y, m.positions[i].z);
               })});
  if (!m.uvs.empty()) {
    a.push_back({"texCoord2f[]", "primvars:st", "vertex",
                 array_value(m.uvs.size(), [&m](Usda& u, std::size_t i) { u.tuple(m.uvs[i].x, m.uvs[i].y); })});
  }
  if (!m.colors.empty()) {
    a.push_back({"color3f[]", "primvars:displayColor", "vertex", array_value(m.colors.size(), [&m](Usda& u, std::size_t i) {
                   u.tuple(m.colors[i].x, m.colors[i].y, m.colors[i].z);
                 })});
  }
  return a;
}

Attrs bark_attrs(const UsdStage& stage) {
  Attrs a = mesh_attrs(*stage.bark);
  for (const UsdPrimvar& v : stage.bark_primvars) {
    const std::string name = "primvars:" + usd_prim_name(v.name);
    if (v.floats.empty()) {
      a.push_back({"int[]", name, "vertex", array_value(v.ints.size(), [&v](Usda& u, std::size_t i) { u.integer(v.ints[i]); })});
    } else {
      a.push_back({"float[]", name, "vertex", array_value(v.floats.size(), [&v](Usda& u, std::size_t i) { u.number(v.floats[i]); })});
    }
  }
  return a;
}

Attrs instancer_attrs(const Instances& s) {
  Attrs a;
  Vec3d lo(0.0), hi(0.0);
  instances_bounds(s, lo, hi);
  a.push_back({"float3[]", "extent", "", text_value(extent_text(lo, hi))});
  a.push_back({"int[]", "protoIndices", "", array_value(s.size(), [&s](Usda& u, std::size_t i) { u.integer(s.prototype[i]); })});
  a.push_back({"point3f[]", "positions", "", array_value(s.size(), [&s](Usda& u, std::size_t i) {
                 u.tuple(s.positions[i].x, s.positions[i].y, s.positions[i].z);
               })});
  // USD writes a quaternion real part first: (w, x, y, z).
  a.push_back({"quath[]", "orientations", "", array_value(s.size(), [&s](Usda& u, std::size_t i) {
                 const auto& q = s.orientations[i];
                 u.tuple(q[3], q[0], q[1], q[2]);
               })});
  a.push_back({"float3[]", "scales", "",
               array_value(s.size(), [&s](Usda& u, std::size_t i) { u.tuple(s.scales[i], s.scales[i], s.scales[i]); })});
  // Per-instance primvars of a PointInstancer take vertex interpolation: one value per instance.
  a.push_back({"color3f[]", "primvars:displayColor", "vertex", array_value(s.size(), [&s](Usda& u, std::size_t i) {
                 u.tuple(s.colors[i].x, s.colors[i].y, s.colors[i].z);
               })});
  a.push_back({"int[]", "primvars:tree_id", "vertex", array_value(s.size(), [&s](Usda& u, std::size_t i) { u.integer(s.tree[i]); })});
  return a;
}

Attrs curves_attrs(const skeleton::Skeleton& s) {
  // One linear curve per unbranched run, from a root or branching node along single children;
  // the lists are shared by the attributes that are made later.
  auto points = std::make_shared<std::vector<std::size_t>>();
  auto counts = std::make_shared<std::vector<std::size_t>>();
  for (const auto& run : s.runs()) {
    for (std::int32_t node : run) points->push_back(static_cast<std::size_t>(node));
    counts->push_back(run.size());
  }
  Vec3d lo(0.0), hi(0.0);
  if (!points->empty()) lo = Vec3d(1e300), hi = Vec3d(-1e300);
  for (std::size_t k : *points) {
    const double r = s.radius.empty() ? 0.0 : s.radius[k];
    for (int a = 0; a < 3; ++a) lo[a] = std::min(lo[a], s.positions[k][a] - r), hi[a] = std::max(hi[a], s.positions[k][a] + r);
  }
  Attrs a;
  a.push_back({"float3[]", "extent", "", text_value(extent_text(lo, hi))});
  a.push_back({"int[]", "curveVertexCounts", "",
               array_value(counts->size(), [counts](Usda& u, std::size_t i) { u.integer(static_cast<long long>((*counts)[i])); })});
  a.push_back({"point3f[]", "points", "", array_value(points->size(), [&s, points](Usda& u, std::size_t i) {
                 const Vec3d& p = s.positions[(*points)[i]];
                 u.tuple(p.x, p.y, p.z);
               })});
  a.push_back({"float[]", "widths", "vertex", array_value(points->size(), [&s, points](Usda& u, std::size_t i) {
                 u.number(s.radius.empty() ? 0.0 : 2.0 * s.radius[(*points)[i]]);
               })});
  return a;
}

// The attributes of one prim over the samples: an attribute whose value is the same at every
// sample is written once; one that changes gets timeSamples (a sample without it: an empty array).
void emit(Usda& u, int level, const std::vector<Attrs>& samples, const std::vector<double>& times) {
  std::vector<const Attr*> order;
  for (const Attrs& attrs : samples) {
    for (const Attr& a : attrs) {
      if (std::none_of(order.begin(), order.end(), [&](const Attr* o) { return o->name == a.name; })) order.push_back(&a);
    }
  }
  for (const Attr* first : order) {
    // Only this attribute's values are made, once per sample, and dropped once written.
    std::vector<std::string> values;
    for (const Attrs& attrs : samples) {
      const auto it = std::find_if(attrs.begin(), attrs.end(), [&](const Attr& a) { return a.name == first->name; });
      values.push_back(it == attrs.end() ? std::string("[]") : it->value());
    }
    const bool constant = std::all_of(values.begin(), values.end(), [&](const std::string& v) { return v == values[0]; });
    u.indent(level), u.raw(first->type), u.raw(" "), u.raw(first->name);
    if (constant) u.raw(" = "), u.big(values[0]);
    if (!first->interpolation.empty()) {
      u.raw(" (\n"), u.indent(level + 1), u.raw("interpolation = \""), u.raw(first->interpolation), u.raw("\"\n"), u.indent(level),
          u.raw(")");
    }
    u.raw("\n");
    if (constant) continue;
    u.indent(level), u.raw(first->type), u.raw(" "), u.raw(first->name), u.raw(".timeSamples = {\n");
    for (std::size_t k = 0; k < values.size(); ++k) {
      u.indent(level + 1), u.number(times[k]), u.raw(": "), u.big(values[k]), u.raw(",\n");
    }
    u.indent(level), u.raw("}\n");
  }
}

void header(Usda& u, const std::string& root, double meters_per_unit, const std::vector<double>& times, double fps) {
  u.raw("#usda 1.0\n(\n    defaultPrim = \""), u.raw(root), u.raw("\"\n");
  if (!times.empty()) {
    u.raw("    endTimeCode = "), u.number(times.back()), u.raw("\n    framesPerSecond = "), u.number(fps);
    u.raw("\n");
  }
  u.raw("    metersPerUnit = "), u.number(meters_per_unit), u.raw("\n");
  if (!times.empty()) {
    u.raw("    startTimeCode = "), u.number(times.front()), u.raw("\n    timeCodesPerSecond = "), u.number(fps), u.raw("\n");
  }
  u.raw("    upAxis = \"Y\"\n)\n\n");
}

// The prototypes of the leaves: the first sample's, which every sample must share.
const Instances* prototypes_of(const std::vector<UsdStage>& samples) {
  const Instances* first = nullptr;
  for (const UsdStage& s : samples) {
    if (!s.leaves || s.leaves->prototypes.empty()) continue;
    if (!first) {
      first = s.leaves;
      continue;
    }
    bool same = s.leaves->names == first->names && s.leaves->prototypes.size() == first->prototypes.size();
    for (std::size_t p = 0; same && p < first->prototypes.size(); ++p) {
      same = s.leaves->prototypes[p].positions == first->prototypes[p].positions &&
             s.leaves->prototypes[p].triangles == first->prototypes[p].triangles;
    }
    if (!same) throw RuntimeError("the leaves change their shapes between frames; one USD stage holds one set of prototypes");
  }
  return first;
}

void write_stage(const std::vector<UsdStage>& samples, const std::vector<double>& times, double fps, std::ostream& out) {
  const UsdStage& base = samples.front();
  const std::string root = usd_prim_name(base.root);
  Usda u;
  u.sink(&out);
  header(u, root, base.meters_per_unit, times, fps);
  u.raw("def Xform \""), u.raw(root), u.raw("\" (\n    kind = \"component\"\n)\n{\n");
  std::vector<Attrs> bark, leaves, curves;
  for (const UsdStage& s : samples) {
    if (s.bark) bark.push_back(bark_attrs(s));
    else if (std::any_of(samples.begin(), samples.end(), [](const UsdStage& o) { return o.bark; })) bark.emplace_back();
    if (s.leaves) leaves.push_back(instancer_attrs(*s.leaves));
    else if (std::any_of(samples.begin(), samples.end(), [](const UsdStage& o) { return o.leaves; })) leaves.emplace_back();
    if (s.skeleton) curves.push_back(curves_attrs(*s.skeleton));
    else if (std::any_of(samples.begin(), samples.end(), [](const UsdStage& o) { return o.skeleton; })) curves.emplace_back();
  }
  if (!bark.empty()) {
    u.raw("    def Mesh \"Bark\"\n    {\n");
    emit(u, 2, bark, times);
    u.raw("        uniform token orientation = \"rightHanded\"\n        uniform token subdivisionScheme = \"none\"\n    }\n");
  }
  const Instances* protos = prototypes_of(samples);
  if (protos) {
    std::vector<std::string> names;
    for (const std::string& n : protos->names) {
      std::string name = usd_prim_name(n, "leaf_");
      while (std::find(names.begin(), names.end(), name) != names.end()) name += "_";
      names.push_back(name);
    }
    u.raw("    def PointInstancer \"Leaves\"\n    {\n");
    u.indent(2), u.raw("rel prototypes = [");
    for (std::size_t p = 0; p < names.size(); ++p) {
      if (p) u.raw(", ");
      u.raw("</"), u.raw(root), u.raw("/Leaves/Prototypes/"), u.raw(names[p]), u.raw(">");
    }
    u.raw("]\n");
    emit(u, 2, leaves, times);
    u.raw("\n        def Scope \"Prototypes\"\n        {\n");
    for (std::size_t p = 0; p < protos->prototypes.size(); ++p) {
      u.raw("            def Mesh \""), u.raw(names[p]), u.raw("\"\n            {\n");
      emit(u, 4, {mesh_attrs(protos->prototypes[p])}, {});
      u.raw("                uniform bool doubleSided = 1\n                uniform token orientation = \"rightHanded\"\n");
      u.raw("                uniform token subdivisionScheme = \"none\"\n            }\n");
    }
    u.raw("        }\n    }\n");
  }
  if (!curves.empty()) {
    u.raw("    def BasisCurves \"Skeleton\"\n    {\n");
    emit(u, 2, curves, times);
    u.raw("        uniform token type = \"linear\"\n        uniform token wrap = \"nonperiodic\"\n    }\n");
  }
  u.raw("}\n");
  u.flush();
}

std::string stage_text(const std::vector<UsdStage>& samples, const std::vector<double>& times, double fps) {
  std::ostringstream out;
  write_stage(samples, times, fps, out);
  return std::move(out).str();
}

void check_stage(const UsdStage& stage) {
  if (!stage.bark && !stage.leaves && !stage.skeleton) throw RuntimeError("a USD stage needs a bark mesh, leaves or a skeleton");
  for (const UsdPrimvar& v : stage.bark_primvars) {
    const std::size_t n = v.floats.empty() ? v.ints.size() : v.floats.size();
    if (!stage.bark || n != stage.bark->positions.size()) {
      throw RuntimeError("internal: the bark primvar '" + v.name + "' does not hold one value per vertex");
    }
  }
}

void write_stage_file(const std::vector<UsdStage>& samples, const std::vector<double>& times, double fps,
                      const std::filesystem::path& path) {
  AtomicFile file(path);
  {
    std::ofstream out(file.temporary_path(), std::ios::binary);
    write_stage(samples, times, fps, out);
    out.close();
    if (!out) throw RuntimeError("cannot write " + path.string());
  }
  file.commit();
}

}  // namespace

std::string usd_prim_name(const std::string& text, const std::string& prefix) {
  std::string name = text;
  for (char& c : name) {
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '_') c = '_';
  }
  if (name.empty() || std::isdigit(static_cast<unsigned char>(name[0]))) name = prefix + name;
  return name;
}

std::string usd_stage_text(const UsdStage& stage) {
  check_stage(stage);
  return stage_text({stage}, {}, 0.0);
}

void write_usd_stage(const UsdStage& stage, const std::filesystem::path& path) {
  check_stage(stage);
  write_stage_file({stage}, {}, 0.0, path);
}

std::string usd_animation_text(const std::vector<UsdStage>& samples, const std::vector<double>& times, double fps) {
  if (samples.empty() || samples.size() != times.size()) throw RuntimeError("internal: a USD animation needs one time per sample");
  for (const UsdStage& s : samples) check_stage(s);
  if (!std::is_sorted(times.begin(), times.end())) throw RuntimeError("internal: USD time samples out of order");
  return stage_text(samples, times, fps);
}

void write_usd_animation(const std::vector<UsdStage>& samples, const std::vector<double>& times, double fps,
                         const std::filesystem::path& path) {
  if (samples.empty() || samples.size() != times.size()) throw RuntimeError("internal: a USD animation needs one time per sample");
  for (const UsdStage& s : samples) check_stage(s);
  if (!std::is_sorted(times.begin(), times.end())) throw RuntimeError("internal: USD time samples out of order");
  write_stage_file(samples, times, fps, path);
}

void write_usd_mesh(const Mesh& mesh, const std::string& name, std::ostream& out) {
  Usda u;
  u.sink(&out);
  header(u, name, 1.0, {}, 0.0);
  u.raw("def Mesh \""), u.raw(name), u.raw("\"\n{\n");
  emit(u, 1, {mesh_attrs(mesh)}, {});
  u.raw("    uniform token orientation = \"rightHanded\"\n    uniform token subdivisionScheme = \"none\"\n}\n");
  u.flush();
}

}  // namespace scatree::io
