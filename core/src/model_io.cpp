// Model files: parsing (strict: unknown keys are errors), building, writing and describing.
#include "binpick/core/model_io.hpp"

#include "binpick/core/error.hpp"
#include "binpick/core/file_util.hpp"
#include "binpick/core/model_recognizability.hpp"

#include <spdlog/spdlog.h>
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <cstdio>
#include <set>
#include <sstream>

namespace binpick {
namespace {

// ---- parsing helpers: every message is "<file>:<line>: <key>: <what is wrong>" ----

struct Ctx {
  std::string file;
  std::string where(const YAML::Node& n, const std::string& key) const {
    return file + ":" + std::to_string(n.Mark().line + 1) + ": " + key;
  }
};

void check_keys(const Ctx& ctx, const YAML::Node& map, const std::string& path, const std::set<std::string>& allowed) {
  require_input(map.IsMap(), ctx.where(map, path) + ": expected a mapping");
  for (const auto& kv : map) {
    const std::string k = kv.first.as<std::string>();
    if (allowed.count(k) == 0) {
      std::string list;
      for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
      throw InputError(ctx.where(kv.first, (path.empty() ? "" : path + ".") + k) + ": unknown key (expected one of: " + list +
                       ")");
    }
  }
}

double as_double(const Ctx& ctx, const YAML::Node& n, const std::string& key) {
  require_input(n.IsScalar(), ctx.where(n, key) + ": expected a number");
  double v = 0;
  try {
    v = n.as<double>();
  } catch (const YAML::Exception&) {
    throw InputError(ctx.where(n, key) + ": expected a number, got '" + n.Scalar() + "'");
  }
  require_input(std::isfinite(v), ctx.where(n, key) + ": expected a finite number, got '" + n.Scalar() + "'");
  return v;
}

double positive(const Ctx& ctx, const YAML::Node& n, const std::string& key) {
  const double v = as_double(ctx, n, key);
  require_input(v > 0, ctx.where(n, key) + ": expected a positive number, got '" + n.Scalar() + "'");
  return v;
}

bool as_bool(const Ctx& ctx, const YAML::Node& n, const std::string& key) {
  try {
    require_input(n.IsScalar(), "");
    return n.as<bool>();
  } catch (const std::exception&) {
    throw InputError(ctx.where(n, key) + ": expected true or false");
  }
}

std::string as_string(const Ctx& ctx, const YAML::Node& n, const std::string& key) {
  require_input(n.IsScalar() && !n.Scalar().empty(), ctx.where(n, key) + ": expected a non-empty string");
  return n.Scalar();
}

Eigen::Vector3d as_vec3(const Ctx& ctx, const YAML::Node& n, const std::string& key) {
  require_input(n.IsSequence() && n.size() == 3, ctx.where(n, key) + ": expected a list of 3 numbers [x, y, z]");
  return {as_double(ctx, n[0], key), as_double(ctx, n[1], key), as_double(ctx, n[2], key)};
}

Eigen::Vector3d as_unit(const Ctx& ctx, const YAML::Node& n, const std::string& key) {
  const Eigen::Vector3d v = as_vec3(ctx, n, key);
  require_input(v.norm() > 1e-9, ctx.where(n, key) + ": expected a non-zero direction");
  return v.normalized();
}

YAML::Node required(const Ctx& ctx, const YAML::Node& map, const std::string& path, const std::string& key) {
  const YAML::Node n = map[key];
  require_input(n.IsDefined() && !n.IsNull(), ctx.where(map, path.empty() ? key : path + "." + key) + ": missing");
  return n;
}

PlanarFeature parse_plane(const Ctx& ctx, const YAML::Node& n, const std::string& path) {
  check_keys(ctx, n, path, {"normal", "offset", "area", "centroid", "rect_center", "rect_u", "rect_v", "rect_half", "ignore"});
  PlanarFeature p;
  p.normal_O = as_unit(ctx, required(ctx, n, path, "normal"), path + ".normal");
  p.offset = as_double(ctx, required(ctx, n, path, "offset"), path + ".offset");
  if (n["area"]) p.area = as_double(ctx, n["area"], path + ".area");
  if (n["centroid"]) p.centroid_O = as_vec3(ctx, n["centroid"], path + ".centroid");
  if (n["rect_center"]) p.rect_center_O = as_vec3(ctx, n["rect_center"], path + ".rect_center");
  if (n["rect_u"]) p.rect_axis_u_O = as_unit(ctx, n["rect_u"], path + ".rect_u");
  p.rect_axis_v_O = p.normal_O.cross(p.rect_axis_u_O).normalized();
  if (n["rect_v"]) p.rect_axis_v_O = as_unit(ctx, n["rect_v"], path + ".rect_v");
  if (n["rect_half"]) {
    const YAML::Node h = n["rect_half"];
    require_input(h.IsSequence() && h.size() == 2, ctx.where(h, path + ".rect_half") + ": expected [half_u, half_v]");
    p.rect_half_u = as_double(ctx, h[0], path + ".rect_half");
    p.rect_half_v = as_double(ctx, h[1], path + ".rect_half");
  }
  if (n["ignore"]) p.ignore = as_bool(ctx, n["ignore"], path + ".ignore");
  return p;
}

CylindricalFeature parse_cylinder(const Ctx& ctx, const YAML::Node& n, const std::string& path) {
  check_keys(ctx, n, path, {"axis", "center", "radius", "half_length", "area", "convex", "ignore"});
  CylindricalFeature c;
  c.axis_O = as_unit(ctx, required(ctx, n, path, "axis"), path + ".axis");
  c.center_O = as_vec3(ctx, required(ctx, n, path, "center"), path + ".center");
  c.radius = positive(ctx, required(ctx, n, path, "radius"), path + ".radius");
  c.half_length = positive(ctx, required(ctx, n, path, "half_length"), path + ".half_length");
  if (n["area"]) c.area = as_double(ctx, n["area"], path + ".area");
  if (n["convex"]) c.convex = as_bool(ctx, n["convex"], path + ".convex");
  if (n["ignore"]) c.ignore = as_bool(ctx, n["ignore"], path + ".ignore");
  return c;
}

template <class F>
void for_each_item(const Ctx& ctx, const YAML::Node& seq, const std::string& key, F&& fn) {
  require_input(seq.IsSequence(), ctx.where(seq, key) + ": expected a list");
  for (std::size_t i = 0; i < seq.size(); ++i) fn(seq[i], key + "[" + std::to_string(i) + "]");
}

// ---- writing helpers ----

std::string num(double v) {
  if (std::abs(v) < 1e-12) return "0";
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.9g", v);
  return buf;
}

void emit_vec(YAML::Emitter& e, const Eigen::Vector3d& v) {
  e << YAML::Flow << YAML::BeginSeq << num(v.x()) << num(v.y()) << num(v.z()) << YAML::EndSeq;
}

void emit_matrix(YAML::Emitter& e, const Eigen::Matrix3d& R) {
  e << YAML::Flow << YAML::BeginSeq;
  for (int r = 0; r < 3; ++r) e << YAML::Flow << YAML::BeginSeq << num(R(r, 0)) << num(R(r, 1)) << num(R(r, 2)) << YAML::EndSeq;
  e << YAML::EndSeq;
}

std::string feature_name(const FeatureRef& f) {
  std::string s = std::to_string(f.index);
  s.insert(s.begin(), f.type == FeatureType::kPlane ? 'p' : 'c');
  return s;
}

void emit_plane(YAML::Emitter& e, const PlanarFeature& p) {
  e << YAML::BeginMap;
  e << YAML::Key << "normal" << YAML::Value;
  emit_vec(e, p.normal_O);
  e << YAML::Key << "offset" << YAML::Value << num(p.offset);
  e << YAML::Key << "area" << YAML::Value << num(p.area);
  e << YAML::Key << "centroid" << YAML::Value;
  emit_vec(e, p.centroid_O);
  e << YAML::Key << "rect_center" << YAML::Value;
  emit_vec(e, p.rect_center_O);
  e << YAML::Key << "rect_u" << YAML::Value;
  emit_vec(e, p.rect_axis_u_O);
  e << YAML::Key << "rect_v" << YAML::Value;
  emit_vec(e, p.rect_axis_v_O);
  e << YAML::Key << "rect_half" << YAML::Value << YAML::Flow << YAML::BeginSeq << num(p.rect_half_u) << num(p.rect_half_v)
    << YAML::EndSeq;
  e << YAML::Key << "ignore" << YAML::Value << p.ignore;
  e << YAML::EndMap;
}

void emit_cylinder(YAML::Emitter& e, const CylindricalFeature& c) {
  e << YAML::BeginMap;
  e << YAML::Key << "axis" << YAML::Value;
  emit_vec(e, c.axis_O);
  e << YAML::Key << "center" << YAML::Value;
  emit_vec(e, c.center_O);
  e << YAML::Key << "radius" << YAML::Value << num(c.radius);
  e << YAML::Key << "half_length" << YAML::Value << num(c.half_length);
  e << YAML::Key << "area" << YAML::Value << num(c.area);
  e << YAML::Key << "convex" << YAML::Value << c.convex;
  e << YAML::Key << "ignore" << YAML::Value << c.ignore;
  e << YAML::EndMap;
}

void emit_recognizability(YAML::Emitter& e, const Recognizability& r) {
  e << YAML::Key << "recognizability" << YAML::Value << YAML::BeginMap;
  e << YAML::Key << "usable_planes" << YAML::Value << r.usable_planes;
  e << YAML::Key << "usable_cylinders" << YAML::Value << r.usable_cylinders;
  e << YAML::Key << "small_features" << YAML::Value << r.small_features;
  e << YAML::Key << "pairs" << YAML::Value << r.pairs;
  e << YAML::Key << "pair_classes" << YAML::Value << YAML::BeginSeq;
  for (const auto& c : r.pair_classes) {
    e << YAML::Flow << YAML::BeginMap;
    e << YAML::Key << "kind" << YAML::Value << c.name();
    e << YAML::Key << "rotations" << YAML::Value << c.rotations;
    if (c.about_revolution_axis) e << YAML::Key << "free_turn" << YAML::Value << "revolution symmetry";
    e << YAML::Key << "translations" << YAML::Value << c.translations;
    e << YAML::Key << "voted" << YAML::Value << c.voted;
    e << YAML::Key << "count" << YAML::Value << c.count;
    e << YAML::EndMap;
  }
  e << YAML::EndSeq;
  e << YAML::Key << "posing_pairs" << YAML::Value << r.posing_pairs;
  e << YAML::Key << "translations" << YAML::Value << r.translations;
  e << YAML::Key << "poseable" << YAML::Value << r.poseable();
  e << YAML::Key << "warnings" << YAML::Value;
  if (r.warnings.empty()) e << YAML::Flow;
  e << YAML::BeginSeq;
  for (const auto& w : r.warnings) e << YAML::DoubleQuoted << w;
  e << YAML::EndSeq;
  e << YAML::EndMap;
}

std::string generic(const std::filesystem::path& p) { return p.generic_string(); }

// The recognizability block of `binpick model`: usable features, pairs by the DOF they fix, warnings.
std::string describe_recognizability(const ObjectModel& model) {
  const RecognizabilityParams params;
  const Recognizability r = recognizability(model, params);
  std::ostringstream os;
  char line[256];
  std::snprintf(line, sizeof line,
                "  recognizability  %d usable features (%d planes, %d cylinders), %d smaller than %.1f cm², %d ignored\n",
                r.usable_planes + r.usable_cylinders, r.usable_planes, r.usable_cylinders, r.small_features,
                params.min_area * 1e4, r.ignored_features);
  os << line;
  if (!r.pair_classes.empty()) {
    os << "    pairs of usable features         count  rotations  translations  voted\n";
    for (const auto& c : r.pair_classes) {
      std::snprintf(line, sizeof line, "    %-30s %7d  %d%-9s  %12d  %s\n", c.name().c_str(), c.count, c.rotations,
                    c.about_revolution_axis ? " + sym" : "", c.translations, c.voted ? "yes" : "no");
      os << line;
    }
  }
  std::snprintf(line, sizeof line,
                "  posing pairs     %lld of %lld fix the orientation in a vote; all features fix %d of 3 translations\n",
                r.posing_pairs, r.pairs, r.translations);
  os << line;
  for (const auto& w : r.warnings) os << "  WARNING: " << w << "\n";
  return os.str();
}

constexpr std::size_t kMaxWrittenPairs = 20000;
constexpr double kPi = 3.14159265358979323846;

}  // namespace

ModelExtractParams ExtractionKeys::applied_to(ModelExtractParams params) const {
  params.coplanar_angle = coplanar_angle.value_or(params.coplanar_angle);
  params.coplanar_offset = coplanar_offset.value_or(params.coplanar_offset);
  params.coplanar_gap = coplanar_gap.value_or(params.coplanar_gap);
  params.min_cylinder_radius = min_cylinder_radius.value_or(params.min_cylinder_radius);
  params.min_cylinder_width = min_cylinder_width.value_or(params.min_cylinder_width);
  params.symmetry_tol = symmetry_tol.value_or(params.symmetry_tol);
  params.symmetry_inlier_fraction = symmetry_inlier_fraction.value_or(params.symmetry_inlier_fraction);
  params.symmetry_max_deviation = symmetry_max_deviation.value_or(params.symmetry_max_deviation);
  return params;
}

ModelFileSpec read_model_spec(const std::filesystem::path& model_yaml) {
  const Ctx ctx{model_yaml.string()};
  const std::string text = read_text_file(model_yaml);
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw InputError(ctx.file + ":" + std::to_string(e.mark.line + 1) + ": invalid YAML: " + e.msg);
  }
  require_input(root.IsMap(), ctx.file + ":1: expected a mapping with keys name, mesh, scale, density or mass, ...");
  check_keys(ctx, root, "",
             {"name", "mesh", "scale", "density", "mass", "convex_parts", "plane_overrides", "cylinder_overrides", "extra_planes",
              "extra_cylinders", "grasps", "extraction", "extracted"});
  ModelFileSpec spec;
  spec.name = root["name"] ? as_string(ctx, root["name"], "name") : model_yaml.stem().string();
  spec.mesh = as_string(ctx, required(ctx, root, "", "mesh"), "mesh");
  if (root["scale"]) spec.scale = positive(ctx, root["scale"], "scale");
  if (root["density"]) spec.density = positive(ctx, root["density"], "density");
  if (root["mass"]) spec.mass = positive(ctx, root["mass"], "mass");
  require_input(!(spec.density && spec.mass), ctx.where(root["mass"], "mass") + ": give density or mass, not both");
  require_input(spec.density || spec.mass, ctx.where(root, "density") + ": missing (give density in kg/m³ or mass in kg)");
  if (root["convex_parts"])
    for_each_item(ctx, root["convex_parts"], "convex_parts",
                  [&](const YAML::Node& n, const std::string& k) { spec.convex_parts.emplace_back(as_string(ctx, n, k)); });
  if (root["plane_overrides"])
    for_each_item(ctx, root["plane_overrides"], "plane_overrides", [&](const YAML::Node& n, const std::string& k) {
      check_keys(ctx, n, k, {"normal", "offset", "angle_tol", "offset_tol", "ignore"});
      PlaneOverride o;
      o.normal_O = as_unit(ctx, required(ctx, n, k, "normal"), k + ".normal");
      if (n["offset"]) o.offset = as_double(ctx, n["offset"], k + ".offset");
      if (n["angle_tol"]) o.angle_tol = positive(ctx, n["angle_tol"], k + ".angle_tol");
      if (n["offset_tol"]) o.offset_tol = positive(ctx, n["offset_tol"], k + ".offset_tol");
      if (n["ignore"]) o.ignore = as_bool(ctx, n["ignore"], k + ".ignore");
      spec.plane_overrides.push_back(o);
    });
  if (root["cylinder_overrides"])
    for_each_item(ctx, root["cylinder_overrides"], "cylinder_overrides", [&](const YAML::Node& n, const std::string& k) {
      check_keys(ctx, n, k, {"axis", "radius", "angle_tol", "radius_tol", "ignore"});
      CylinderOverride o;
      o.axis_O = as_unit(ctx, required(ctx, n, k, "axis"), k + ".axis");
      if (n["radius"]) o.radius = positive(ctx, n["radius"], k + ".radius");
      if (n["angle_tol"]) o.angle_tol = positive(ctx, n["angle_tol"], k + ".angle_tol");
      if (n["radius_tol"]) o.radius_tol = positive(ctx, n["radius_tol"], k + ".radius_tol");
      if (n["ignore"]) o.ignore = as_bool(ctx, n["ignore"], k + ".ignore");
      spec.cylinder_overrides.push_back(o);
    });
  if (root["extra_planes"])
    for_each_item(ctx, root["extra_planes"], "extra_planes",
                  [&](const YAML::Node& n, const std::string& k) { spec.extra_planes.push_back(parse_plane(ctx, n, k)); });
  if (root["extra_cylinders"])
    for_each_item(ctx, root["extra_cylinders"], "extra_cylinders",
                  [&](const YAML::Node& n, const std::string& k) { spec.extra_cylinders.push_back(parse_cylinder(ctx, n, k)); });
  if (root["grasps"])
    for_each_item(ctx, root["grasps"], "grasps", [&](const YAML::Node& n, const std::string& k) {
      check_keys(ctx, n, k, {"contact_a", "contact_b", "approach", "approach_range", "jaw_opening", "quality"});
      GraspPoint g;
      g.contact_a_O = as_vec3(ctx, required(ctx, n, k, "contact_a"), k + ".contact_a");
      g.contact_b_O = as_vec3(ctx, required(ctx, n, k, "contact_b"), k + ".contact_b");
      require_input((g.contact_b_O - g.contact_a_O).norm() > 1e-6,
                    ctx.where(n, k) + ": contact_a and contact_b must be distinct points");
      if (n["approach"]) g.approach_O = as_vec3(ctx, n["approach"], k + ".approach");
      if (g.approach_O.norm() > 0) g.approach_O.normalize();
      if (n["approach_range"]) {
        g.approach_range = as_double(ctx, n["approach_range"], k + ".approach_range");
        require_input(g.approach_range >= 0 && g.approach_range <= kPi, ctx.where(n["approach_range"], k + ".approach_range") +
                                                                            ": expected an angle in [0, pi] rad, got '" +
                                                                            n["approach_range"].Scalar() + "'");
        require_input(g.approach_O.norm() > 0, ctx.where(n["approach_range"], k + ".approach_range") +
                                                   ": needs a non-zero approach (the middle of the range)");
      }
      if (n["quality"]) {
        const YAML::Node qn = n["quality"];
        const std::string qk = k + ".quality";
        check_keys(ctx, qn, qk, {"score", "com_offset", "contact", "cone_margin"});
        const auto in_range = [&](const char* key, double lo, double hi) {
          const double v = as_double(ctx, required(ctx, qn, qk, key), qk + "." + key);
          require_input(v >= lo && v <= hi, ctx.where(qn[key], qk + "." + key) + ": expected a value in [" + num(lo) + ", " +
                                                num(hi) + "], got '" + qn[key].Scalar() + "'");
          return v;
        };
        GraspQuality q;
        q.score = in_range("score", 0.0, 1.0);
        q.com_offset = in_range("com_offset", 0.0, 10.0);
        q.contact = in_range("contact", 0.0, 1.0);
        q.cone_margin = in_range("cone_margin", 0.0, kPi / 2);
        g.quality = q;
      }
      g.jaw_opening = positive(ctx, required(ctx, n, k, "jaw_opening"), k + ".jaw_opening");
      require_input(g.jaw_opening >= (g.contact_b_O - g.contact_a_O).norm(),
                    ctx.where(n["jaw_opening"], k + ".jaw_opening") + ": must be at least the contact distance " +
                        num((g.contact_b_O - g.contact_a_O).norm()) + " m");
      spec.grasps.push_back(g);
    });
  if (root["extraction"]) {
    const YAML::Node x = root["extraction"];
    check_keys(ctx, x, "extraction",
               {"coplanar_angle", "coplanar_offset", "coplanar_gap", "min_cylinder_radius", "min_cylinder_width",
                "symmetry_tol", "symmetry_inlier_fraction", "symmetry_max_deviation"});
    auto in_range = [&](const char* key, double hi, const char* unit, double lo = 0.0) -> std::optional<double> {
      const YAML::Node n = x[key];
      if (!n) return std::nullopt;
      const std::string k = std::string("extraction.") + key;
      const double v = as_double(ctx, n, k);
      require_input(v >= lo && v <= hi, ctx.where(n, k) + ": expected a number in [" + num(lo) + ", " + num(hi) + "] " +
                                            unit + ", got '" + n.Scalar() + "'");
      return v;
    };
    spec.extraction.coplanar_angle = in_range("coplanar_angle", 0.35, "rad");
    spec.extraction.coplanar_offset = in_range("coplanar_offset", 0.005, "m");
    spec.extraction.coplanar_gap = in_range("coplanar_gap", 0.05, "m");
    spec.extraction.min_cylinder_radius = in_range("min_cylinder_radius", 0.1, "m");
    spec.extraction.min_cylinder_width = in_range("min_cylinder_width", 0.1, "m");
    spec.extraction.symmetry_tol = in_range("symmetry_tol", 0.1, "of the diameter");
    spec.extraction.symmetry_inlier_fraction = in_range("symmetry_inlier_fraction", 1.0, "of the samples", 0.5);
    spec.extraction.symmetry_max_deviation = in_range("symmetry_max_deviation", 0.5, "of the diameter");
  }
  if (root["extracted"]) {
    const YAML::Node x = root["extracted"];
    check_keys(
        ctx, x, "extracted",
        {"triangles", "watertight", "area", "volume", "mass", "diameter", "planes", "cylinders", "pair_count", "pairs",
         "boundary_box", "symmetry_center", "continuous_symmetry_axis", "symmetries", "usable_features", "recognizability"});
  }
  return spec;
}

ObjectModel build_model(const ModelFileSpec& spec, const std::filesystem::path& base_dir, const std::string& source,
                        const ModelExtractParams& params_in, std::vector<std::string>* warnings) {
  ModelExtractParams params = spec.extraction.applied_to(params_in);
  if (spec.density) params.density = *spec.density;
  const std::filesystem::path mesh_path = base_dir / spec.mesh;
  TriangleMesh mesh = load_mesh(mesh_path, spec.scale);
  ObjectModel model;
  try {
    model = extract_model(std::move(mesh), mesh_path.string(), params, warnings);
  } catch (const InputError& e) {
    // Name the model file too: the scale that fixes wrong units is set there.
    throw InputError(source + ": mesh: " + e.what());
  }
  model.name = spec.name;
  model.source = source;
  if (spec.mass) model.mass = *spec.mass;
  for (std::size_t i = 0; i < spec.plane_overrides.size(); ++i) {
    const PlaneOverride& o = spec.plane_overrides[i];
    int matched = 0;
    for (auto& p : model.planes) {
      if (p.normal_O.dot(o.normal_O) < std::cos(o.angle_tol)) continue;
      if (o.offset && std::abs(p.offset - *o.offset) > o.offset_tol) continue;
      p.ignore = o.ignore;
      ++matched;
    }
    require_input(matched > 0, source + ": plane_overrides[" + std::to_string(i) + "]: no extracted plane has normal [" +
                                   num(o.normal_O.x()) + ", " + num(o.normal_O.y()) + ", " + num(o.normal_O.z()) + "]" +
                                   (o.offset ? " and offset " + num(*o.offset) : std::string()));
  }
  for (std::size_t i = 0; i < spec.cylinder_overrides.size(); ++i) {
    const CylinderOverride& o = spec.cylinder_overrides[i];
    int matched = 0;
    for (auto& c : model.cylinders) {
      if (std::abs(c.axis_O.dot(o.axis_O)) < std::cos(o.angle_tol)) continue;
      if (o.radius && std::abs(c.radius - *o.radius) > o.radius_tol) continue;
      c.ignore = o.ignore;
      ++matched;
    }
    require_input(matched > 0, source + ": cylinder_overrides[" + std::to_string(i) + "]: no extracted cylinder has axis [" +
                                   num(o.axis_O.x()) + ", " + num(o.axis_O.y()) + ", " + num(o.axis_O.z()) + "]" +
                                   (o.radius ? " and radius " + num(*o.radius) : std::string()));
  }
  model.planes.insert(model.planes.end(), spec.extra_planes.begin(), spec.extra_planes.end());
  model.cylinders.insert(model.cylinders.end(), spec.extra_cylinders.begin(), spec.extra_cylinders.end());
  rebuild_pair_table(model);
  model.grasps = spec.grasps;
  for (const auto& part : spec.convex_parts) {
    TriangleMesh m = load_mesh(base_dir / part, spec.scale);
    require_input(m.is_watertight() && m.volume() > 0,
                  source + ": convex_parts: " + (base_dir / part).string() + " is not a closed, outward-facing mesh");
    model.convex_parts.push_back(std::move(m));
  }
  return model;
}

ObjectModel load_model(const std::filesystem::path& model_yaml, const ModelExtractParams& params,
                       std::vector<std::string>* warnings) {
  const ModelFileSpec spec = read_model_spec(model_yaml);
  ObjectModel model = build_model(spec, model_yaml.parent_path(), model_yaml.string(), params, warnings);
  // A stale record (mesh or tolerances changed since the file was written) must not pass silently.
  const YAML::Node root = YAML::Load(read_text_file(model_yaml));
  const YAML::Node x = root["extracted"];
  if (x) {
    const Ctx ctx{model_yaml.string()};
    auto check_count = [&](const char* key, std::size_t have) {
      const YAML::Node n = x[key];
      if (!n) return;
      require_input(n.IsSequence(), ctx.where(n, std::string("extracted.") + key) + ": expected a list");
      require_input(n.size() == have, ctx.where(n, std::string("extracted.") + key) + ": the file records " +
                                          std::to_string(n.size()) + " but the mesh gives " + std::to_string(have) +
                                          ": regenerate the model file (binpick model)");
    };
    check_count("planes", model.planes.size());
    check_count("cylinders", model.cylinders.size());
    if (x["planes"])
      for (std::size_t i = 0; i < x["planes"].size(); ++i) {
        const std::string k = "extracted.planes[" + std::to_string(i) + "]";
        const PlanarFeature p = parse_plane(ctx, x["planes"][i], k);
        require_input(
            p.normal_O.dot(model.planes[i].normal_O) > std::cos(0.01) && std::abs(p.offset - model.planes[i].offset) < 1e-3,
            ctx.where(x["planes"][i], k) +
                ": differs from the plane extracted from the mesh: regenerate "
                "the model file (binpick model)");
      }
  }
  return model;
}

void write_model_file(const ObjectModel& model, const ModelFileSpec& spec, const std::filesystem::path& model_yaml) {
  YAML::Emitter e;
  e << YAML::Comment(
      "binpick object model (paper §2). The keys above `extracted` are declared; `extracted` is "
      "written by the extraction and checked when the file is loaded. SI units, object frame.");
  e << YAML::BeginMap;
  e << YAML::Key << "name" << YAML::Value << (spec.name.empty() ? model.name : spec.name);
  e << YAML::Key << "mesh" << YAML::Value << generic(spec.mesh);
  e << YAML::Key << "scale" << YAML::Value << num(spec.scale);
  if (spec.mass)
    e << YAML::Key << "mass" << YAML::Value << num(*spec.mass);
  else
    e << YAML::Key << "density" << YAML::Value << num(spec.density.value_or(1000.0));
  if (!spec.convex_parts.empty()) {
    e << YAML::Key << "convex_parts" << YAML::Value << YAML::BeginSeq;
    for (const auto& p : spec.convex_parts) e << generic(p);
    e << YAML::EndSeq;
  }
  if (!spec.plane_overrides.empty()) {
    e << YAML::Key << "plane_overrides" << YAML::Value << YAML::BeginSeq;
    for (const auto& o : spec.plane_overrides) {
      e << YAML::BeginMap << YAML::Key << "normal" << YAML::Value;
      emit_vec(e, o.normal_O);
      if (o.offset) e << YAML::Key << "offset" << YAML::Value << num(*o.offset);
      e << YAML::Key << "ignore" << YAML::Value << o.ignore << YAML::EndMap;
    }
    e << YAML::EndSeq;
  }
  if (!spec.cylinder_overrides.empty()) {
    e << YAML::Key << "cylinder_overrides" << YAML::Value << YAML::BeginSeq;
    for (const auto& o : spec.cylinder_overrides) {
      e << YAML::BeginMap << YAML::Key << "axis" << YAML::Value;
      emit_vec(e, o.axis_O);
      if (o.radius) e << YAML::Key << "radius" << YAML::Value << num(*o.radius);
      e << YAML::Key << "ignore" << YAML::Value << o.ignore << YAML::EndMap;
    }
    e << YAML::EndSeq;
  }
  if (!spec.extra_planes.empty()) {
    e << YAML::Key << "extra_planes" << YAML::Value << YAML::BeginSeq;
    for (const auto& p : spec.extra_planes) emit_plane(e, p);
    e << YAML::EndSeq;
  }
  if (!spec.extra_cylinders.empty()) {
    e << YAML::Key << "extra_cylinders" << YAML::Value << YAML::BeginSeq;
    for (const auto& c : spec.extra_cylinders) emit_cylinder(e, c);
    e << YAML::EndSeq;
  }
  if (!spec.grasps.empty()) {
    e << YAML::Key << "grasps" << YAML::Value << YAML::BeginSeq;
    for (const auto& g : spec.grasps) {
      e << YAML::BeginMap;
      e << YAML::Key << "contact_a" << YAML::Value;
      emit_vec(e, g.contact_a_O);
      e << YAML::Key << "contact_b" << YAML::Value;
      emit_vec(e, g.contact_b_O);
      e << YAML::Key << "approach" << YAML::Value;
      emit_vec(e, g.approach_O);
      if (g.approach_O.norm() > 0) e << YAML::Key << "approach_range" << YAML::Value << num(g.approach_range);
      e << YAML::Key << "jaw_opening" << YAML::Value << num(g.jaw_opening);
      if (g.quality) {
        e << YAML::Key << "quality" << YAML::Value << YAML::Flow << YAML::BeginMap;
        e << YAML::Key << "score" << YAML::Value << num(g.quality->score);
        e << YAML::Key << "com_offset" << YAML::Value << num(g.quality->com_offset);
        e << YAML::Key << "contact" << YAML::Value << num(g.quality->contact);
        e << YAML::Key << "cone_margin" << YAML::Value << num(g.quality->cone_margin);
        e << YAML::EndMap;
      }
      e << YAML::EndMap;
    }
    e << YAML::EndSeq;
  }
  const ModelExtractParams tolerances = spec.extraction.applied_to({});
  e << YAML::Key << "extraction" << YAML::Value << YAML::BeginMap;
  e << YAML::Key << "coplanar_angle" << YAML::Value << num(tolerances.coplanar_angle);
  e << YAML::Key << "coplanar_offset" << YAML::Value << num(tolerances.coplanar_offset);
  e << YAML::Key << "coplanar_gap" << YAML::Value << num(tolerances.coplanar_gap);
  e << YAML::Key << "min_cylinder_radius" << YAML::Value << num(tolerances.min_cylinder_radius);
  e << YAML::Key << "min_cylinder_width" << YAML::Value << num(tolerances.min_cylinder_width);
  e << YAML::Key << "symmetry_tol" << YAML::Value << num(tolerances.symmetry_tol);
  e << YAML::Key << "symmetry_inlier_fraction" << YAML::Value << num(tolerances.symmetry_inlier_fraction);
  e << YAML::Key << "symmetry_max_deviation" << YAML::Value << num(tolerances.symmetry_max_deviation);
  e << YAML::EndMap;
  e << YAML::Key << "extracted" << YAML::Value << YAML::BeginMap;
  e << YAML::Key << "triangles" << YAML::Value << model.mesh.triangles.size();
  e << YAML::Key << "watertight" << YAML::Value << model.mesh.is_watertight();
  e << YAML::Key << "area" << YAML::Value << num(model.mesh.area());
  e << YAML::Key << "volume" << YAML::Value << num(model.mesh.volume());
  e << YAML::Key << "mass" << YAML::Value << num(model.mass);
  e << YAML::Key << "diameter" << YAML::Value << num(model.diameter);
  e << YAML::Key << "usable_features" << YAML::Value << usable_feature_count(model);
  e << YAML::Key << "planes" << YAML::Value << YAML::BeginSeq;
  for (const auto& p : model.planes) emit_plane(e, p);
  e << YAML::EndSeq;
  e << YAML::Key << "cylinders" << YAML::Value << YAML::BeginSeq;
  for (const auto& c : model.cylinders) emit_cylinder(e, c);
  e << YAML::EndSeq;
  // [first, second, angle]: p3 = planes[3], c0 = cylinders[0]. A mesh with hundreds of faces (a
  // scanned or CAD part) would write ~10⁵ lines that load_model recomputes anyway: count only.
  e << YAML::Key << "pair_count" << YAML::Value << model.pairs.size();
  if (model.pairs.size() <= kMaxWrittenPairs) {
    e << YAML::Key << "pairs" << YAML::Value << YAML::BeginSeq;
    for (const auto& pr : model.pairs)
      e << YAML::Flow << YAML::BeginSeq << feature_name(pr.first) << feature_name(pr.second) << num(pr.angle) << YAML::EndSeq;
    e << YAML::EndSeq;
  }
  e << YAML::Key << "boundary_box" << YAML::Value << YAML::BeginMap;
  e << YAML::Key << "center" << YAML::Value;
  emit_vec(e, model.boundary_box.X_AB.translation());
  e << YAML::Key << "rotation" << YAML::Value;
  emit_matrix(e, model.boundary_box.X_AB.linear());
  e << YAML::Key << "half_extents" << YAML::Value;
  emit_vec(e, model.boundary_box.half_extents);
  e << YAML::EndMap;
  e << YAML::Key << "symmetry_center" << YAML::Value;
  emit_vec(e, model.symmetry_center_O);
  e << YAML::Key << "continuous_symmetry_axis" << YAML::Value;
  emit_vec(e, model.continuous_symmetry_axis_O);
  e << YAML::Key << "symmetries" << YAML::Value << YAML::BeginSeq;
  for (const auto& R : model.symmetries) emit_matrix(e, R);
  e << YAML::EndSeq;
  emit_recognizability(e, recognizability(model));
  e << YAML::EndMap;
  e << YAML::EndMap;
  require_input(e.good(), model_yaml.string() + ": internal YAML emitter error: " + e.GetLastError());
  const std::string text = std::string(e.c_str()) + "\n";
  write_atomically(model_yaml, [&](std::ostream& os) { os << text; });
}

ModelFileSpec spec_for_mesh(const std::filesystem::path& mesh, const std::filesystem::path& model_yaml, double scale,
                            double density) {
  ModelFileSpec spec;
  spec.name = mesh.stem().string();
  const std::filesystem::path base = model_yaml.parent_path().empty() ? std::filesystem::path(".") : model_yaml.parent_path();
  std::error_code ec;
  std::filesystem::path rel = std::filesystem::relative(mesh, base, ec);
  spec.mesh = ec || rel.empty() ? std::filesystem::absolute(mesh) : rel;
  spec.scale = scale;
  spec.density = density;
  return spec;
}

std::string describe_model(const ObjectModel& model) {
  std::ostringstream os;
  char line[256];
  double plane_area = 0, cyl_area = 0;
  int ignored = 0;
  for (const auto& p : model.planes) {
    plane_area += p.area;
    ignored += p.ignore ? 1 : 0;
  }
  for (const auto& c : model.cylinders) {
    cyl_area += c.area;
    ignored += c.ignore ? 1 : 0;
  }
  const double mesh_area = model.mesh.area();
  const int k = usable_feature_count(model);
  os << "model " << model.name << " (" << model.source.string() << ")\n";
  std::snprintf(line, sizeof line, "  mesh             %zu triangles, %zu vertices, %s\n", model.mesh.triangles.size(),
                model.mesh.vertices.size(), model.mesh.is_watertight() ? "watertight" : "NOT watertight");
  os << line;
  std::snprintf(line, sizeof line, "  area / volume    %.1f cm² / %.2f cm³, mass %.4g kg, diameter %.1f mm\n", mesh_area * 1e4,
                model.mesh.volume() * 1e6, model.mass, model.diameter * 1e3);
  os << line;
  std::snprintf(line, sizeof line, "  planes           %zu (%.1f cm², %.1f %% of the mesh area)\n", model.planes.size(),
                plane_area * 1e4, mesh_area > 0 ? 100 * plane_area / mesh_area : 0.0);
  os << line;
  std::snprintf(line, sizeof line, "  cylinders        %zu (%.1f cm², %.1f %% of the mesh area)\n", model.cylinders.size(),
                cyl_area * 1e4, mesh_area > 0 ? 100 * cyl_area / mesh_area : 0.0);
  os << line;
  std::snprintf(line, sizeof line, "  covered          %.1f %% of the mesh area by features\n",
                mesh_area > 0 ? 100 * (plane_area + cyl_area) / mesh_area : 0.0);
  os << line;
  std::snprintf(line, sizeof line, "  features used    %d (%d ignored), pair table %zu = k(k-1)\n", k, ignored,
                model.pairs.size());
  os << line;
  const auto& b = model.boundary_box;
  std::snprintf(line, sizeof line, "  boundary box     %.1f x %.1f x %.1f mm at %s\n", 2e3 * b.half_extents.x(),
                2e3 * b.half_extents.y(), 2e3 * b.half_extents.z(), to_string(b.X_AB).c_str());
  os << line;
  std::snprintf(line, sizeof line, "  symmetries       %zu discrete rotation%s%s\n", model.symmetries.size(),
                model.symmetries.size() == 1 ? " (identity only)" : "s",
                model.continuous_symmetry_axis_O.norm() > 0 ? ", plus continuous rotation about an axis" : "");
  os << line;
  if (model.continuous_symmetry_axis_O.norm() > 0) {
    const auto& a = model.continuous_symmetry_axis_O;
    std::snprintf(line, sizeof line, "  revolution axis  [%.3f %.3f %.3f]\n", a.x(), a.y(), a.z());
    os << line;
  }
  std::snprintf(line, sizeof line, "  grasps           %zu, convex parts %zu\n", model.grasps.size(), model.convex_parts.size());
  os << line;
  os << "  #   type      normal/axis              offset/radius   area cm²  rect/length mm   ignore\n";
  for (std::size_t i = 0; i < model.planes.size(); ++i) {
    const auto& p = model.planes[i];
    std::snprintf(line, sizeof line, "  p%-3zu plane     [%6.3f %6.3f %6.3f]   %8.2f mm   %8.2f  %6.1f x %-6.1f  %s\n", i,
                  p.normal_O.x(), p.normal_O.y(), p.normal_O.z(), p.offset * 1e3, p.area * 1e4, 2e3 * p.rect_half_u,
                  2e3 * p.rect_half_v, p.ignore ? "yes" : "");
    os << line;
  }
  for (std::size_t i = 0; i < model.cylinders.size(); ++i) {
    const auto& c = model.cylinders[i];
    std::snprintf(line, sizeof line, "  c%-3zu %-9s [%6.3f %6.3f %6.3f]   r %6.2f mm   %8.2f  %6.1f          %s\n", i,
                  c.convex ? "cylinder" : "bore", c.axis_O.x(), c.axis_O.y(), c.axis_O.z(), c.radius * 1e3, c.area * 1e4,
                  2e3 * c.half_length, c.ignore ? "yes" : "");
    os << line;
  }
  os << describe_recognizability(model);
  return os.str();
}

}  // namespace binpick
