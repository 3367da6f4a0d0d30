#include "render/leaves.h"

#include <algorithm>
#include <cmath>

#include "core/error.h"
#include "core/random.h"

namespace scatree::render {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kStalk = 0.01;  // half width of a compound leaf's stalk and of a fern's rachis

struct Builder {
  io::Mesh mesh;
  std::uint32_t add(double x, double y) {
    mesh.positions.emplace_back(static_cast<float>(x), static_cast<float>(y), 0.0f);
    return static_cast<std::uint32_t>(mesh.positions.size() - 1);
  }
  void triangle(std::uint32_t a, std::uint32_t b, std::uint32_t c) {
    const Vec3f& p = mesh.positions[a];
    const Vec3f& q = mesh.positions[b];
    const Vec3f& r = mesh.positions[c];
    const double area = (static_cast<double>(q.x) - p.x) * (static_cast<double>(r.y) - p.y) -
                        (static_cast<double>(q.y) - p.y) * (static_cast<double>(r.x) - p.x);
    if (area > 0) mesh.triangles.push_back({a, b, c});  // zero-area slivers at cusps are left out
  }
  // A fan from `centre` over points given counter-clockwise around it, closed.
  void fan(double cx, double cy, const std::vector<std::pair<double, double>>& ring, bool closed) {
    const std::uint32_t c = add(cx, cy);
    std::vector<std::uint32_t> ids;
    for (const auto& [x, y] : ring) ids.push_back(add(x, y));
    for (std::size_t k = 0; k + 1 < ids.size(); ++k) triangle(c, ids[k], ids[k + 1]);
    if (closed) triangle(c, ids.back(), ids.front());
  }
  // A convex polygon of n corners inscribed in the ellipse of semi-axes ax (across) and ay
  // (along), its along axis turned `angle` radians clockwise from +y, from the corner at the
  // axis's lower end, fanned from that corner: n - 2 triangles.
  void ellipse(double cx, double cy, double ax, double ay, int n, double angle = 0) {
    const double along_x = std::sin(angle), along_y = std::cos(angle), across_x = along_y, across_y = -along_x;
    std::vector<std::uint32_t> ids;
    for (int k = 0; k < n; ++k) {
      const double t = -kPi / 2 + 2 * kPi * k / n, u = ax * std::cos(t), v = ay * std::sin(t);
      ids.push_back(add(cx + (u * across_x + v * along_x), cy + (u * across_y + v * along_y)));
    }
    for (int k = 1; k + 1 < n; ++k) triangle(ids[0], ids[static_cast<std::size_t>(k)], ids[static_cast<std::size_t>(k) + 1]);
  }
  // The stalk of a compound leaf (or the rachis of a fern): kStalk either side of x = 0, from
  // the petiole up to `top`, two triangles.
  void stalk(double top) {
    const std::uint32_t a = add(-kStalk, 0), b = add(kStalk, 0), c = add(kStalk, top), d = add(-kStalk, top);
    triangle(a, b, c);
    triangle(a, c, d);
  }
  // A blade of `length` from (bx, by) along the direction `angle` radians clockwise from +y,
  // of half width length * half_width(t) at t in [0, 1] along it (zero at both ends), in `rows`
  // rows of two triangles; the petiole and the tip rows hold one each: 2 rows - 2 triangles.
  template <class HalfWidth>
  void blade(double bx, double by, double length, double angle, int rows, HalfWidth half_width) {
    const double along_x = std::sin(angle), along_y = std::cos(angle), across_x = along_y, across_y = -along_x;
    auto at = [&](double t, double h) {
      return add(bx + length * (t * along_x + h * across_x), by + length * (t * along_y + h * across_y));
    };
    std::uint32_t left = at(0, 0), right = left;
    for (int i = 1; i <= rows; ++i) {
      const double t = static_cast<double>(i) / rows, h = half_width(t);
      const std::uint32_t l = h > 0 ? at(t, -h) : at(t, 0);
      const std::uint32_t r = h > 0 ? at(t, h) : l;
      triangle(left, right, r);
      triangle(left, r, l);
      left = l, right = r;
    }
  }
};

// Lanceolate half width along the length t in [0, 1]: widest at a third.
double lanceolate_half_width(double t) { return 0.9 * t * (1 - t) * (1 - t); }

constexpr double kMapleDepth = 0.35;  // lobe depth of r = R (1 + m cos 5(theta - pi/2)), R = 0.5

double fern_leaflet(int i) { return 0.22 * (1.0 - i / 9.0); }

// Willow: a blunt base (sqrt t) and a long drawn-out tip ((1 - t)^1.5), widest at a quarter of
// the length, about 8.5 times as long as wide.
constexpr double kWillowWidth = 0.18;
double willow_half_width(double t) { return kWillowWidth * std::sqrt(t) * std::pow(1 - t, 1.5); }

// Oak: an obovate envelope a t^0.75 (1 - t)^0.5 (widest at 0.6, a rounded tip) cut into
// kOakLobes lobes a side, the last one the tip; |cos| makes the lobes round and the sinuses,
// at t = (j + 1/2) / kOakLobes, sharp notches of kOakDepth of the envelope.
constexpr int kOakLobes = 5;
constexpr double kOakWidth = 0.65, kOakDepth = 0.55;
double oak_half_width(double t) {
  const double lobes = 1 - kOakDepth * (1 - std::fabs(std::cos(kPi * kOakLobes * t)));
  return kOakWidth * std::pow(t, 0.75) * std::sqrt(1 - t) * lobes;
}

// Ginkgo: a fan about the petiole, r(phi) = R (1 - e (|phi| / spread)^6 - d max(0, 1 - |phi| / w))
// for |phi| <= spread from +y: rounded outer corners and a V notch in the middle of the margin.
// Its highest points are the notch's shoulders, phi = +-w; R puts them at y = 1.
constexpr double kGinkgoSpread = 75 * kPi / 180, kGinkgoCorner = 0.3;
constexpr double kGinkgoNotchHalfAngle = 6 * kPi / 180, kGinkgoNotchDepth = 0.3;
double ginkgo_scale() {
  const double u = kGinkgoNotchHalfAngle / kGinkgoSpread;
  return 1 / ((1 - kGinkgoCorner * std::pow(u, 6)) * std::cos(kGinkgoNotchHalfAngle));
}
double ginkgo_radius(double phi) {
  const double a = std::fabs(phi);
  return ginkgo_scale() * (1 - kGinkgoCorner * std::pow(a / kGinkgoSpread, 6) -
                           kGinkgoNotchDepth * std::max(0.0, 1 - a / kGinkgoNotchHalfAngle));
}

// Trifoliate: three elliptic leaflets (semi-axes across, along). The stalk runs from the petiole
// through the junction on to the terminal leaflet's base (its petiolule); the terminal leaflet
// ends at y = 1, and the two lateral ones, turned +-kTrifoliateAngle, have their bases
// kTrifoliateGap from the junction, clear of the stalk and the terminal leaflet.
constexpr double kTrifoliateJunction = 0.3, kTerminalBase = 0.4, kTrifoliateGap = 0.04, kTrifoliateAngle = 63 * kPi / 180;
constexpr double kTerminalAcross = 0.14, kTerminalAlong = 0.5 * (1 - kTerminalBase);
constexpr double kLateralAcross = 0.11, kLateralAlong = 0.26;

// Palmate: seven narrow leaflets fanning out kPalmateStep apart from the junction at the top of
// the stalk, their bases kPalmateGap from it (the stalk runs on to the middle one's), the middle
// one reaching y = 1 and the outer ones shorter; each has a blade profile t (1 - t)^1.5 (widest
// at 0.4, about seven times as long as wide). Each stays inside its own wedge of half angle
// kPalmateStep / 2 (its half width is below its distance from the junction times sin 13.5
// degrees), so no two touch.
constexpr double kPalmateJunction = 0.25, kPalmateGap = 0.03, kPalmateStep = 27 * kPi / 180, kPalmateWidth = 0.38;
double palmate_length(int k) {  // k = -3 .. 3, 0 the middle
  static const double relative[4] = {1.0, 0.86, 0.64, 0.4};
  return relative[std::abs(k)] * (1 - kPalmateJunction - kPalmateGap);
}
double palmate_half_width(double t) { return kPalmateWidth * t * std::pow(1 - t, 1.5); }

// Adaptive Simpson's rule of f over [a, b] to an absolute tolerance.
template <class F>
double simpson(const F& f, double a, double b, double fa, double fm, double fb, double whole, double tolerance, int depth) {
  const double m = 0.5 * (a + b), lm = 0.5 * (a + m), rm = 0.5 * (m + b);
  const double flm = f(lm), frm = f(rm);
  const double left = (m - a) / 6 * (fa + 4 * flm + fm), right = (b - m) / 6 * (fm + 4 * frm + fb);
  if (depth <= 0 || std::fabs(left + right - whole) <= 15 * tolerance) return left + right + (left + right - whole) / 15;
  return simpson(f, a, m, fa, flm, fm, left, tolerance / 2, depth - 1) + simpson(f, m, b, fm, frm, fb, right, tolerance / 2, depth - 1);
}
template <class F>
double integrate(const F& f, double a, double b) {
  const double fa = f(a), fm = f(0.5 * (a + b)), fb = f(b);
  return simpson(f, a, b, fa, fm, fb, (b - a) / 6 * (fa + 4 * fm + fb), 1e-13, 50);
}

// The oak's area, 2 * integral of its half width: no closed form, so adaptive Simpson's rule on
// the half width itself, piece by piece between the sinuses where it has a corner (the
// infinite slopes at t = 0 and 1 only make the recursion go deeper there).
double oak_area() {
  double area = 0, a = 0;
  for (int j = 0; j <= kOakLobes; ++j) {
    const double b = j < kOakLobes ? (j + 0.5) / kOakLobes : 1.0;
    area += 2 * integrate(oak_half_width, a, b);
    a = b;
  }
  return area;
}

}  // namespace

const std::vector<std::string>& leaf_shape_names() {
  static const std::vector<std::string> names{"ellipse", "lanceolate", "heart", "maple", "needles", "round", "fan",
                                              "fern", "oak", "ginkgo", "willow", "trifoliate", "palmate"};
  return names;
}

LeafShape leaf_shape_from_name(const std::string& name) {
  const auto& names = leaf_shape_names();
  const auto it = std::find(names.begin(), names.end(), name);
  if (it == names.end()) {
    std::string all;
    for (const auto& n : names) all += (all.empty() ? "" : ", ") + n;
    throw RuntimeError("unknown leaf shape '" + name + "', expected one of " + all);
  }
  return static_cast<LeafShape>(it - names.begin());
}

double leaf_shape_area(LeafShape shape) {
  switch (shape) {
    case LeafShape::kEllipse: return kPi * 0.25 * 0.5;
    case LeafShape::kLanceolate: return 2 * 0.9 / 12.0;  // 2 * integral of 0.9 t (1 - t)^2
    case LeafShape::kHeart: return 1.5 * kPi * 0.25;      // cardioid, a = 0.5
    case LeafShape::kMaple: return kPi * 0.25 * (1 + kMapleDepth * kMapleDepth / 2);
    case LeafShape::kNeedles: return 7 * 0.5 * 0.9 * 0.04;  // seven rhombi
    case LeafShape::kRound: return kPi * 0.25;
    case LeafShape::kFan: return 0.5 * (100.0 * kPi / 180.0);  // sector of radius 1, 100 degrees
    case LeafShape::kFern: {
      double area = 2 * kStalk;  // the rachis
      for (int i = 0; i < 8; ++i) area += 2 * kPi * fern_leaflet(i) * 0.04;
      return area;
    }
    case LeafShape::kOak: {
      static const double area = oak_area();
      return area;
    }
    case LeafShape::kGinkgo: {
      // Twice the integral over phi in [0, S] of r^2 / 2, with r = R (1 - e (phi / S)^6 - d n),
      // n = max(0, 1 - phi / w), by hand: (1 - e u^6)^2 gives S (1 - 2e/7 + e^2/13); over [0, w]
      // the notch adds -2d * integral (1 - e u^6) n = -d w + d e w^7 / (28 S^6), and d^2 n^2
      // adds d^2 w / 3.
      const double S = kGinkgoSpread, e = kGinkgoCorner, w = kGinkgoNotchHalfAngle, d = kGinkgoNotchDepth;
      const double R = ginkgo_scale();
      return R * R * (S * (1 - 2 * e / 7 + e * e / 13) - d * w + d * e * std::pow(w, 7) / (28 * std::pow(S, 6)) + d * d * w / 3);
    }
    // 2 a * integral of t^(1/2) (1 - t)^(3/2) = 2 a B(3/2, 5/2) = 2 a pi / 16.
    case LeafShape::kWillow: return 2 * kWillowWidth * kPi / 16;
    case LeafShape::kTrifoliate:
      return 2 * kStalk * kTerminalBase + kPi * (kTerminalAcross * kTerminalAlong + 2 * kLateralAcross * kLateralAlong);
    case LeafShape::kPalmate: {
      // Each leaflet: 2 c L^2 * integral of t (1 - t)^(3/2) = 2 c L^2 B(2, 5/2) = 2 c L^2 * 4/35.
      double area = 2 * kStalk * (kPalmateJunction + kPalmateGap);  // the stalk, up to the middle leaflet
      for (int k = -3; k <= 3; ++k) area += 2 * kPalmateWidth * palmate_length(k) * palmate_length(k) * 4 / 35;
      return area;
    }
  }
  return 0.0;
}

io::Mesh leaf_outline(LeafShape shape, int resolution) {
  const int r = std::clamp(resolution, kMinLeafResolution, kMaxLeafResolution);
  Builder b;
  switch (shape) {
    case LeafShape::kEllipse: b.ellipse(0, 0.5, 0.25, 0.5, r + 2); break;
    case LeafShape::kRound: b.ellipse(0, 0.5, 0.5, 0.5, r + 2); break;
    case LeafShape::kLanceolate: b.blade(0, 0, 1, 0, r / 2 + 1, lanceolate_half_width); break;
    case LeafShape::kWillow: b.blade(0, 0, 1, 0, r / 2 + 1, willow_half_width); break;
    case LeafShape::kOak: {
      // Rows on every sinus and lobe tip and between: a multiple of the ten half lobes.
      const int per_half_lobe = std::max(3, (r + 5) / 10);
      b.blade(0, 0, 1, 0, 2 * kOakLobes * per_half_lobe, oak_half_width);
      break;
    }
    case LeafShape::kGinkgo: {
      // The notch's bottom and shoulders are corners of the ring; the rest of the margin, from
      // the shoulders out to the sides, takes the remaining triangles.
      // phi runs clockwise from +y, so the ring runs from +spread down to -spread.
      const int side = std::max(1, (r - 2) / 2);
      std::vector<double> angles;
      for (int k = 0; k <= side; ++k) angles.push_back(kGinkgoSpread - (kGinkgoSpread - kGinkgoNotchHalfAngle) * k / side);
      angles.push_back(0);
      for (int k = side; k >= 0; --k) angles.push_back(-kGinkgoSpread + (kGinkgoSpread - kGinkgoNotchHalfAngle) * k / side);
      std::vector<std::pair<double, double>> ring;
      for (double phi : angles) ring.emplace_back(ginkgo_radius(phi) * std::sin(phi), ginkgo_radius(phi) * std::cos(phi));
      b.fan(0, 0, ring, false);
      break;
    }
    case LeafShape::kHeart: {
      // Cardioid r = a (1 + cos phi), phi from +y; the cusp (the notch of a cordate leaf) at the petiole.
      std::vector<std::pair<double, double>> ring;
      const int n = r + 2;  // the first and last points sit on the cusp: their triangles are dropped
      for (int k = 0; k <= n; ++k) {
        const double phi = kPi - 2 * kPi * k / n, rho = 0.5 * (1 + std::cos(phi));
        ring.emplace_back(rho * std::sin(phi), rho * std::cos(phi));
      }
      // The angle about the cusp is pi/2 - phi: phi decreasing runs counter-clockwise.
      b.fan(0, 0, ring, false);
      break;
    }
    case LeafShape::kMaple: {
      const double cy = 0.5 * (1 - kMapleDepth);
      std::vector<std::pair<double, double>> ring;
      const int n = 5 * std::max(3, (2 * r + 4) / 5);  // a multiple of the five lobes, about 2r
      for (int k = 0; k < n; ++k) {
        const double t = kPi / 2 + 2 * kPi * k / n, rho = 0.5 * (1 + kMapleDepth * std::cos(5 * (t - kPi / 2)));
        ring.emplace_back(rho * std::cos(t), cy + rho * std::sin(t));
      }
      b.fan(0, cy, ring, true);
      break;
    }
    case LeafShape::kNeedles:
      for (int j = 0; j < 7; ++j) {
        const double a = (-30.0 + 10.0 * j) * kPi / 180.0;
        const double dx = std::sin(a), dy = std::cos(a), px = std::cos(a), py = -std::sin(a);
        const std::uint32_t base = b.add(0.1 * dx, 0.1 * dy), tip = b.add(dx, dy);
        const std::uint32_t right = b.add(0.55 * dx + 0.02 * px, 0.55 * dy + 0.02 * py);
        const std::uint32_t left = b.add(0.55 * dx - 0.02 * px, 0.55 * dy - 0.02 * py);
        b.triangle(base, right, tip);
        b.triangle(base, tip, left);
      }
      break;
    case LeafShape::kFan: {
      std::vector<std::pair<double, double>> ring;
      for (int k = 0; k <= r; ++k) {
        const double t = (40.0 + 100.0 * k / r) * kPi / 180.0;
        ring.emplace_back(std::cos(t), std::sin(t));
      }
      b.fan(0, 0, ring, false);
      break;
    }
    case LeafShape::kFern: {
      b.stalk(1);  // the rachis
      const int m = std::max(4, r / 4 + 2);  // corners of each of the 16 leaflets
      for (int i = 0; i < 8; ++i) {
        const double y = 0.15 + 0.1 * i, ax = fern_leaflet(i);
        b.ellipse(kStalk + ax, y, ax, 0.04, m);
        b.ellipse(-kStalk - ax, y, ax, 0.04, m);
      }
      break;
    }
    case LeafShape::kTrifoliate: {
      b.stalk(kTerminalBase);
      const int m = std::max(4, r / 2 + 2);  // corners of each of the three leaflets
      b.ellipse(0, kTerminalBase + kTerminalAlong, kTerminalAcross, kTerminalAlong, m);
      for (double angle : {-kTrifoliateAngle, kTrifoliateAngle}) {
        const double reach = kTrifoliateGap + kLateralAlong;
        b.ellipse(reach * std::sin(angle), kTrifoliateJunction + reach * std::cos(angle), kLateralAcross, kLateralAlong, m, angle);
      }
      break;
    }
    case LeafShape::kPalmate: {
      b.stalk(kPalmateJunction + kPalmateGap);
      const int rows = std::max(3, r / 4 + 1);  // per leaflet
      for (int k = -3; k <= 3; ++k) {
        const double angle = k * kPalmateStep;
        b.blade(kPalmateGap * std::sin(angle), kPalmateJunction + kPalmateGap * std::cos(angle), palmate_length(k), angle, rows,
                palmate_half_width);
      }
      break;
    }
  }
  // Inscribed polygons fall short of the curve's area: widen to the exact area, so a leaf covers
  // the same at every resolution.
  io::Mesh& mesh = b.mesh;
  double area = 0;
  for (const auto& t : mesh.triangles) {
    const Vec3d p(mesh.positions[t[0]]), q(mesh.positions[t[1]]), w(mesh.positions[t[2]]);
    area += 0.5 * ((q - p) % (w - p)).z;
  }
  const double widen = area > 0 ? leaf_shape_area(shape) / area : 1.0;
  for (Vec3f& p : mesh.positions) p.x = static_cast<float>(p.x * widen);
  mesh.normals.assign(mesh.positions.size(), Vec3f(0, 0, 1));
  for (const Vec3f& p : mesh.positions) mesh.uvs.emplace_back(p.x + 0.5f, p.y);
  return mesh;
}

Vec3f hsv_to_rgb(const Vec3d& hsv) {
  const double h = (hsv.x - std::floor(hsv.x)) * 6.0, s = std::clamp(hsv.y, 0.0, 1.0), v = std::clamp(hsv.z, 0.0, 1.0);
  const int i = static_cast<int>(h) % 6;
  const double f = h - std::floor(h), p = v * (1 - s), q = v * (1 - s * f), t = v * (1 - s * (1 - f));
  const double rgb[6][3] = {{v, t, p}, {q, v, p}, {p, v, t}, {p, q, v}, {t, p, v}, {v, p, q}};
  return Vec3f(static_cast<float>(rgb[i][0]), static_cast<float>(rgb[i][1]), static_cast<float>(rgb[i][2]));
}

Vec3d rgb_to_hsv(const Vec3f& c) {
  const double r = c.x, g = c.y, b = c.z, mx = std::max({r, g, b}), mn = std::min({r, g, b}), d = mx - mn;
  double h = 0;
  if (d > 0) {
    if (mx == r) h = std::fmod((g - b) / d + 6.0, 6.0);
    else if (mx == g) h = (b - r) / d + 2.0;
    else h = (r - g) / d + 4.0;
  }
  return Vec3d(h / 6.0, mx > 0 ? d / mx : 0.0, mx);
}

io::Instances make_leaves(const skeleton::Skeleton& tree, const LeafSettings& s) {
  if (tree.size() == 0) throw RuntimeError("the skeleton has no nodes");
  if (s.shapes.empty() || s.palette.empty()) throw RuntimeError("leaves need at least one shape and one colour");
  struct Spot {
    std::int32_t node;
    Vec3d position;
    double scale;
    int type;
  };
  std::vector<Spot> spots;
  if (s.where == LeafSettings::Where::kSpots) {
    if (tree.leaves.empty()) {
      throw RuntimeError("the skeleton has no leaf spots (give the attraction points a leaf_chance, or use where = tips)");
    }
    for (const auto& l : tree.leaves) spots.push_back({l.node, Vec3d(l.position), l.scale, l.type});
  } else {
    std::vector<char> has_child(tree.size(), 0);
    for (std::int32_t p : tree.parent) {
      if (p >= 0) has_child[static_cast<std::size_t>(p)] = 1;
    }
    for (std::size_t i = 0; i < tree.size(); ++i) {
      if (!has_child[i] && tree.parent[i] >= 0) spots.push_back({static_cast<std::int32_t>(i), tree.positions[i], 1.0, -1});
    }
  }
  io::Instances out;
  for (LeafShape shape : s.shapes) {
    // A shape named twice is one prototype, picked by both types.
    const std::string& name = leaf_shape_names()[static_cast<std::size_t>(shape)];
    if (std::find(out.names.begin(), out.names.end(), name) != out.names.end()) continue;
    out.prototypes.push_back(leaf_outline(shape, s.resolution));
    out.names.push_back(name);
  }
  std::vector<std::uint32_t> shape_prototype;
  for (LeafShape shape : s.shapes) {
    const std::string& name = leaf_shape_names()[static_cast<std::size_t>(shape)];
    shape_prototype.push_back(static_cast<std::uint32_t>(std::find(out.names.begin(), out.names.end(), name) - out.names.begin()));
  }
  const Vec3d sun = s.sun.length() > 0 ? s.sun.normalized() : Vec3d(0, 1, 0);

  auto unit = [](RandomStream& r) {
    for (;;) {
      const Vec3d v(r.uniform(-1, 1), r.uniform(-1, 1), r.uniform(-1, 1));
      const double l2 = v.length2();
      if (l2 > 1e-6 && l2 <= 1) return v / std::sqrt(l2);
    }
  };
  for (std::size_t i = 0; i < spots.size(); ++i) {
    const Spot& spot = spots[i];
    const auto node = static_cast<std::size_t>(spot.node);
    const std::int32_t tree_id = tree.tree.empty() ? 0 : tree.tree[node];
    RandomStream tree_draw = RandomStream::substream(s.seed ^ 0x7ea5ull, static_cast<std::uint64_t>(tree_id));
    const Vec3d base = rgb_to_hsv(s.palette[tree_draw.uniform_int(s.palette.size())]);
    // Growth direction at the node, so leaves lean outwards along their twig.
    Vec3d along(0, 1, 0);
    if (tree.parent[node] >= 0) {
      const Vec3d d = tree.positions[node] - tree.positions[static_cast<std::size_t>(tree.parent[node])];
      if (d.length() > 0) along = d.normalized();
    }
    const double bark = tree.radius.empty() ? 0.0 : tree.radius[node];
    for (int k = 0; k < s.per_spot; ++k) {
      RandomStream r = RandomStream::substream(s.seed, i * static_cast<std::uint64_t>(s.per_spot) + static_cast<std::uint64_t>(k));
      const std::size_t which = spot.type >= 0 ? static_cast<std::size_t>(spot.type) % s.shapes.size()
                                               : static_cast<std::size_t>(r.uniform_int(s.shapes.size()));
      const double length = r.uniform(s.length_min, s.length_max) * spot.scale;
      if (!(length > 0)) continue;  // a spot not grown yet (skeleton_grow): no leaf, the others unchanged
      Vec3d n = unit(r) * (1.0 - s.sun_bias) + sun * s.sun_bias;
      if (n.length() < 1e-6) n = sun;
      n.normalize();
      Vec3d axis = unit(r) + along;
      axis -= n * (axis ^ n);
      if (axis.length() < 1e-6) axis = std::fabs(n.x) < 0.9 ? Vec3d(1, 0, 0) % n : Vec3d(0, 1, 0) % n;
      axis.normalize();
      const Vec3d side = axis % n;
      const Vec3d petiole = spot.position + axis * bark;
      const Vec3d hsv = base + Vec3d(r.uniform(-1, 1) * s.hsv_jitter.x, r.uniform(-1, 1) * s.hsv_jitter.y, r.uniform(-1, 1) * s.hsv_jitter.z);
      const Vec3f colour = hsv_to_rgb(hsv);
      // The leaf's frame: width along `side`, length along `axis`, its face towards `n`.
      out.prototype.push_back(shape_prototype[which]);
      out.positions.emplace_back(petiole);
      out.orientations.push_back(io::quaternion_from_frame(side, axis, n));
      out.scales.push_back(static_cast<float>(length));
      out.colors.push_back(colour);
      out.tree.push_back(tree_id);
      out.node.push_back(spot.node);
    }
  }
  return out;
}

}  // namespace scatree::render
