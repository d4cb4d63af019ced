// URDF -> RobotModel. A structural pre-check over the XML (tinyxml, the parser urdfdom itself
// uses) gives exact one-line messages for the mistakes urdfdom only logs; urdfdom then builds the
// model we read joints and collision geometry from.
#include "binpick/planning/robot_model.hpp"

#include "binpick/core/error.hpp"
#include "binpick/core/mesh.hpp"

#include <console_bridge/console.h>
#include <tinyxml.h>
#include <urdf_parser/urdf_parser.h>

#include <spdlog/spdlog.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <functional>
#include <fstream>
#include <mutex>
#include <set>
#include <sstream>

namespace binpick::planning {
namespace {

std::string squote(const std::string& s) { return "'" + s + "'"; }

// Strict "C" numbers: from_chars never looks at the locale, and we demand the whole token.
bool parse_numbers(const char* text, std::size_t expected, std::vector<double>& out) {
  out.clear();
  if (text == nullptr) return false;
  std::string_view s(text);
  std::size_t i = 0;
  while (i < s.size()) {
    while (i < s.size() && (s[i] == ' ' || s[i] == '\t' || s[i] == '\n' || s[i] == '\r')) ++i;
    if (i >= s.size()) break;
    std::size_t j = i;
    while (j < s.size() && !(s[j] == ' ' || s[j] == '\t' || s[j] == '\n' || s[j] == '\r')) ++j;
    double v = 0.0;
    const char* first = s.data() + i;
    const char* last = s.data() + j;
    if (*first == '+') ++first;
    auto [ptr, ec] = std::from_chars(first, last, v);
    if (ec != std::errc() || ptr != last || !std::isfinite(v)) return false;
    out.push_back(v);
    i = j;
  }
  return out.size() == expected;
}

class UrdfChecker {
 public:
  explicit UrdfChecker(std::filesystem::path path) : path_(std::move(path)) {}

  [[noreturn]] void fail(const std::string& what) const { throw InputError(path_.string() + ": " + what); }

  void number_attr(const TiXmlElement* e, const char* attr, std::size_t n, const std::string& where, bool required) const {
    const char* v = e->Attribute(attr);
    if (v == nullptr) {
      if (required) fail(where + ": missing attribute '" + attr + "'");
      return;
    }
    std::vector<double> values;
    if (!parse_numbers(v, n, values))
      fail(where + " attribute '" + attr + "': " + squote(v) + " is not " + std::to_string(n) +
           (n == 1 ? " number" : " numbers") + " in plain C format (decimal point '.', spaces between)");
  }

  void origin(const TiXmlElement* parent, const std::string& where) const {
    if (const TiXmlElement* o = parent->FirstChildElement("origin")) {
      number_attr(o, "xyz", 3, where + " <origin>", false);
      number_attr(o, "rpy", 3, where + " <origin>", false);
    }
  }

  void geometry(const TiXmlElement* g, const std::string& where) const {
    for (const TiXmlElement* s = g->FirstChildElement(); s != nullptr; s = s->NextSiblingElement()) {
      const std::string kind = s->Value();
      const std::string w = where + " <" + kind + ">";
      if (kind == "box") number_attr(s, "size", 3, w, true);
      if (kind == "cylinder") {
        number_attr(s, "radius", 1, w, true);
        number_attr(s, "length", 1, w, true);
      }
      if (kind == "sphere") number_attr(s, "radius", 1, w, true);
      if (kind == "mesh") {
        number_attr(s, "scale", 3, w, false);
        if (s->Attribute("filename") == nullptr) fail(w + ": missing attribute 'filename'");
      }
    }
  }

  void check(const TiXmlDocument& doc) {
    const TiXmlElement* robot = doc.RootElement();
    if (robot == nullptr || std::string(robot->Value()) != "robot") fail("the root element must be <robot>");
    std::vector<std::string> link_order;
    std::set<std::string> links;
    for (const TiXmlElement* l = robot->FirstChildElement("link"); l; l = l->NextSiblingElement("link")) {
      const char* name = l->Attribute("name");
      if (name == nullptr) fail("a <link> has no name");
      if (!links.insert(name).second) fail("link " + squote(name) + " is defined twice");
      link_order.emplace_back(name);
      for (const char* tag : {"collision", "visual"}) {
        for (const TiXmlElement* c = l->FirstChildElement(tag); c; c = c->NextSiblingElement(tag)) {
          const std::string where = "link " + squote(name) + " <" + tag + ">";
          origin(c, where);
          if (const TiXmlElement* g = c->FirstChildElement("geometry")) geometry(g, where);
        }
      }
    }
    if (links.empty()) fail("the robot has no <link>");

    std::map<std::string, std::vector<std::string>> parent_joints;  // child link -> joints
    std::map<std::string, std::vector<std::string>> children;       // parent link -> child links
    std::set<std::string> joints;
    for (const TiXmlElement* j = robot->FirstChildElement("joint"); j; j = j->NextSiblingElement("joint")) {
      const char* name_c = j->Attribute("name");
      if (name_c == nullptr) fail("a <joint> has no name");
      const std::string name = name_c;
      const std::string where = "joint " + squote(name);
      if (!joints.insert(name).second) fail(where + " is defined twice");
      const char* type_c = j->Attribute("type");
      if (type_c == nullptr) fail(where + ": missing attribute 'type'");
      const std::string type = type_c;
      if (type != "revolute" && type != "continuous" && type != "fixed")
        fail(where + ": type " + squote(type) + " is not supported (expected revolute, continuous or fixed)");
      origin(j, where);
      const TiXmlElement* parent = j->FirstChildElement("parent");
      const TiXmlElement* child = j->FirstChildElement("child");
      if (parent == nullptr || parent->Attribute("link") == nullptr) fail(where + ": missing <parent link=...>");
      if (child == nullptr || child->Attribute("link") == nullptr) fail(where + ": missing <child link=...>");
      const std::string p = parent->Attribute("link");
      const std::string c = child->Attribute("link");
      if (!links.count(p)) fail(where + ": parent link " + squote(p) + " is not defined");
      if (!links.count(c)) fail(where + ": child link " + squote(c) + " is not defined");
      if (type != "fixed") {
        if (const TiXmlElement* a = j->FirstChildElement("axis")) {
          number_attr(a, "xyz", 3, where + " <axis>", false);
          std::vector<double> v;
          if (a->Attribute("xyz") && parse_numbers(a->Attribute("xyz"), 3, v) && Eigen::Vector3d(v[0], v[1], v[2]).norm() < 1e-9)
            fail(where + " <axis>: the axis must not be zero");
        }
      }
      if (type == "revolute") {
        const TiXmlElement* lim = j->FirstChildElement("limit");
        if (lim == nullptr || lim->Attribute("lower") == nullptr || lim->Attribute("upper") == nullptr)
          fail(where + " is revolute but has no <limit lower=... upper=...>");
        number_attr(lim, "lower", 1, where + " <limit>", true);
        number_attr(lim, "upper", 1, where + " <limit>", true);
        std::vector<double> lo, hi;
        parse_numbers(lim->Attribute("lower"), 1, lo);
        parse_numbers(lim->Attribute("upper"), 1, hi);
        if (!(lo[0] < hi[0]))
          fail(where + " <limit>: lower " + lim->Attribute("lower") + " must be below upper " + lim->Attribute("upper"));
      }
      parent_joints[c].push_back(name);
      children[p].push_back(c);
    }

    // A cycle first (it also makes some link a child twice or leaves no root), then two parents.
    std::map<std::string, int> state;  // 0 new, 1 on stack, 2 done
    std::vector<std::string> stack;
    std::function<void(const std::string&)> dfs = [&](const std::string& l) {
      state[l] = 1;
      stack.push_back(l);
      for (const std::string& c : children[l]) {
        if (state[c] == 1) {
          std::string cyc;
          auto it = std::find(stack.begin(), stack.end(), c);
          for (; it != stack.end(); ++it) cyc += *it + " -> ";
          fail("the joints form a cycle: " + cyc + c);
        }
        if (state[c] == 0) dfs(c);
      }
      stack.pop_back();
      state[l] = 2;
    };
    for (const std::string& l : link_order)
      if (state[l] == 0) dfs(l);
    for (const auto& [link, js] : parent_joints)
      if (js.size() > 1)
        fail("link " + squote(link) + " is the child of two joints (" + squote(js[0]) + ", " + squote(js[1]) + ")");
    std::vector<std::string> roots;
    for (const std::string& l : link_order)
      if (!parent_joints.count(l)) roots.push_back(l);
    if (roots.size() > 1) {
      std::string list;
      for (const auto& r : roots) list += (list.empty() ? "" : ", ") + squote(r);
      fail("several root links (" + list + "): a robot needs exactly one");
    }
  }

 private:
  std::filesystem::path path_;
};

// urdfdom reports through console_bridge; capture its messages for our exception instead of
// letting them go to the terminal. The handler is process-wide, so loads are serialized.
class CaptureHandler : public console_bridge::OutputHandler {
 public:
  void log(const std::string& text, console_bridge::LogLevel level, const char*, int) override {
    if (level >= console_bridge::CONSOLE_BRIDGE_LOG_WARN) messages += (messages.empty() ? "" : "; ") + text;
  }
  std::string messages;
};

std::filesystem::path resolve_mesh(const std::string& uri, const std::filesystem::path& urdf, const UrdfLoadOptions& options,
                                   const std::string& where) {
  const std::string pkg_prefix = "package://";
  const std::string file_prefix = "file://";
  if (uri.rfind(pkg_prefix, 0) == 0) {
    const std::string rest = uri.substr(pkg_prefix.size());
    const auto slash = rest.find('/');
    const std::string pkg = rest.substr(0, slash);
    const std::string rel = slash == std::string::npos ? "" : rest.substr(slash + 1);
    if (auto it = options.package_dirs.find(pkg); it != options.package_dirs.end()) return it->second / rel;
    for (std::filesystem::path dir = std::filesystem::absolute(urdf).parent_path(); !dir.empty(); dir = dir.parent_path()) {
      if (dir.filename() == pkg) return dir / rel;
      if (dir == dir.parent_path()) break;
    }
    throw InputError(urdf.string() + ": " + where + ": package " + squote(pkg) + " of mesh " + squote(uri) +
                     " is unknown (no such ancestor folder; pass its folder in package_dirs)");
  }
  if (uri.rfind(file_prefix, 0) == 0) return uri.substr(file_prefix.size());
  const std::filesystem::path p(uri);
  return p.is_absolute() ? p : urdf.parent_path() / p;
}

Pose to_pose(const urdf::Pose& p) {
  Pose X = Pose::Identity();
  X.linear() = Eigen::Quaterniond(p.rotation.w, p.rotation.x, p.rotation.y, p.rotation.z).normalized().toRotationMatrix();
  X.translation() = Eigen::Vector3d(p.position.x, p.position.y, p.position.z);
  return X;
}

LinkShape to_shape(const urdf::Collision& c, const std::filesystem::path& urdf, const UrdfLoadOptions& options,
                   const std::string& link) {
  LinkShape s;
  s.X_LS = to_pose(c.origin);
  const std::string where = "link " + squote(link) + " <collision>";
  switch (c.geometry->type) {
    case urdf::Geometry::BOX: {
      const auto& b = static_cast<const urdf::Box&>(*c.geometry);
      s.kind = LinkShape::Kind::kBox;
      s.half_extents = 0.5 * Eigen::Vector3d(b.dim.x, b.dim.y, b.dim.z);
      break;
    }
    case urdf::Geometry::CYLINDER: {
      const auto& y = static_cast<const urdf::Cylinder&>(*c.geometry);
      s.kind = LinkShape::Kind::kCylinder;
      s.radius = y.radius;
      s.length = y.length;
      break;
    }
    case urdf::Geometry::SPHERE: {
      s.kind = LinkShape::Kind::kSphere;
      s.radius = static_cast<const urdf::Sphere&>(*c.geometry).radius;
      break;
    }
    case urdf::Geometry::MESH: {
      const auto& m = static_cast<const urdf::Mesh&>(*c.geometry);
      s.kind = LinkShape::Kind::kMesh;
      s.mesh_file = resolve_mesh(m.filename, urdf, options, where);
      if (!std::filesystem::exists(s.mesh_file))
        throw InputError(urdf.string() + ": " + where + ": mesh file " + squote(s.mesh_file.string()) + " does not exist");
      TriangleMesh mesh = load_mesh(s.mesh_file, 1.0);
      const Eigen::Vector3d scale(m.scale.x, m.scale.y, m.scale.z);
      s.vertices_S.reserve(mesh.vertices.size());
      for (const auto& v : mesh.vertices) s.vertices_S.push_back(v.cwiseProduct(scale));
      s.triangles = std::move(mesh.triangles);
      break;
    }
  }
  return s;
}

OrientedBox shapes_bounding_box(const std::vector<LinkShape>& shapes) {
  Aabb box;
  for (const LinkShape& s : shapes) {
    std::vector<Eigen::Vector3d> pts;
    if (s.kind == LinkShape::Kind::kMesh) {
      pts = s.vertices_S;
    } else {
      Eigen::Vector3d h = s.half_extents;
      if (s.kind == LinkShape::Kind::kCylinder) h = Eigen::Vector3d(s.radius, s.radius, 0.5 * s.length);
      if (s.kind == LinkShape::Kind::kSphere) h = Eigen::Vector3d::Constant(s.radius);
      for (int c = 0; c < 8; ++c) pts.emplace_back((c & 1 ? 1 : -1) * h.x(), (c & 2 ? 1 : -1) * h.y(), (c & 4 ? 1 : -1) * h.z());
    }
    for (const auto& p : pts) box.extend(s.X_LS * p);
  }
  OrientedBox out;
  if (!box.empty()) {
    out.X_AB.translation() = box.center();
    out.half_extents = 0.5 * box.size();
  }
  return out;
}

}  // namespace

int RobotModel::dof() const {
  int n = 0;
  for (const auto& s : segments) n += s.movable ? 1 : 0;
  return n;
}
std::vector<double> RobotModel::lower_limits() const {
  std::vector<double> v;
  for (const auto& s : segments)
    if (s.movable) v.push_back(s.lower);
  return v;
}
std::vector<double> RobotModel::upper_limits() const {
  std::vector<double> v;
  for (const auto& s : segments)
    if (s.movable) v.push_back(s.upper);
  return v;
}

Pose flange_to_gripper(const GripperModel& gripper) {
  const std::vector<OrientedBox> boxes = gripper_boxes_G(gripper, gripper.max_opening);
  const OrientedBox& palm = boxes.at(0);
  Pose X_FG = Pose::Identity();
  X_FG.translation() = Eigen::Vector3d(0, 0, -(palm.X_AB.translation().z() - palm.half_extents.z()));
  return X_FG;
}

RobotModel load_robot_urdf(const std::filesystem::path& urdf, const UrdfLoadOptions& options) {
  std::ifstream in(urdf, std::ios::binary);
  if (!in) throw InputError(urdf.string() + ": cannot open the URDF file");
  std::stringstream buffer;
  buffer << in.rdbuf();
  const std::string xml = buffer.str();

  TiXmlDocument doc;
  doc.Parse(xml.c_str());
  if (doc.Error())
    throw InputError(urdf.string() + ":" + std::to_string(doc.ErrorRow()) + ": not well-formed XML: " + doc.ErrorDesc());
  UrdfChecker(urdf).check(doc);

  urdf::ModelInterfaceSharedPtr model;
  {
    static std::mutex mutex;
    std::lock_guard lock(mutex);
    CaptureHandler capture;
    console_bridge::OutputHandler* previous = console_bridge::getOutputHandler();
    console_bridge::useOutputHandler(&capture);
    try {
      model = urdf::parseURDF(xml);
    } catch (const std::exception& e) {
      capture.messages += std::string(capture.messages.empty() ? "" : "; ") + e.what();
    }
    console_bridge::useOutputHandler(previous);
    if (!model) throw InputError(urdf.string() + ": urdfdom rejected the file: " + capture.messages);
  }

  RobotModel robot;
  robot.name = model->getName();
  robot.source = urdf;
  robot.X_TipF = options.X_TipF;

  // Tip: explicit, else tool0, else the single leaf.
  std::string tip = options.tip_link;
  if (tip.empty()) {
    if (model->getLink("tool0")) {
      tip = "tool0";
    } else {
      std::vector<std::string> leaves;
      for (const auto& [name, link] : model->links_)
        if (link->child_joints.empty()) leaves.push_back(name);
      if (leaves.size() != 1) {
        std::string list;
        for (const auto& l : leaves) list += (list.empty() ? "" : ", ") + squote(l);
        throw InputError(urdf.string() + ": several leaf links (" + list + "): name the tip link");
      }
      tip = leaves[0];
    }
  }
  urdf::LinkConstSharedPtr tip_link = model->getLink(tip);
  if (!tip_link) throw InputError(urdf.string() + ": tip link " + squote(tip) + " is not a link of the robot");

  std::vector<urdf::LinkConstSharedPtr> chain;
  for (urdf::LinkConstSharedPtr l = tip_link; l; l = l->getParent()) chain.push_back(l);
  std::reverse(chain.begin(), chain.end());
  if (model->links_.size() > chain.size())
    spdlog::debug("{}: {} links off the root-tip chain are ignored", urdf.string(), model->links_.size() - chain.size());

  for (std::size_t i = 0; i < chain.size(); ++i) {
    RobotLink link;
    link.name = chain[i]->name;
    for (const auto& c : chain[i]->collision_array)
      if (c && c->geometry) link.shapes.push_back(to_shape(*c, urdf, options, link.name));
    if (link.shapes.empty() && chain[i]->collision && chain[i]->collision->geometry)
      link.shapes.push_back(to_shape(*chain[i]->collision, urdf, options, link.name));
    link.bounding_box_L = shapes_bounding_box(link.shapes);
    robot.links.push_back(std::move(link));
    if (i == 0) continue;
    const urdf::Joint& j = *chain[i]->parent_joint;
    ChainSegment seg;
    seg.joint_name = j.name;
    seg.X_PJ = to_pose(j.parent_to_joint_origin_transform);
    seg.child_link = static_cast<int>(i);
    seg.movable = j.type == urdf::Joint::REVOLUTE || j.type == urdf::Joint::CONTINUOUS;
    if (seg.movable) {
      seg.axis_J = Eigen::Vector3d(j.axis.x, j.axis.y, j.axis.z).normalized();
      if (j.type == urdf::Joint::REVOLUTE) {
        seg.lower = j.limits->lower;
        seg.upper = j.limits->upper;
      } else {
        // A continuous joint turns freely; two turns either way keep IK continuity unconstrained.
        seg.lower = -4.0 * M_PI;
        seg.upper = 4.0 * M_PI;
      }
    }
    robot.segments.push_back(seg);
  }
  if (robot.dof() == 0)
    throw InputError(urdf.string() + ": no revolute joint between root " + squote(chain.front()->name) + " and tip " +
                     squote(tip));
  build_collision_cache(robot);
  return robot;
}

RobotModel load_project_arm(const std::filesystem::path& source_dir) {
  return load_robot_urdf(source_dir / "models" / "arm" / "arm.urdf");
}

RobotModel load_planning_robot(const std::filesystem::path& robot_urdf, const std::filesystem::path& source_dir) {
  return robot_urdf.empty() ? load_project_arm(source_dir) : load_robot_urdf(robot_urdf);
}

}  // namespace binpick::planning
