#include "binpick/app/manifest.hpp"

#include "binpick/core/error.hpp"
#include "binpick/core/file_util.hpp"
#include "binpick/core/model_io.hpp"
#include "binpick/core/sha256.hpp"
#include "binpick/core/source_paths.hpp"

#include <charconv>
#include <sstream>
#include <set>

namespace binpick::app {

long long Shard::size(long long trials) const {
  const long long first = index - 1;
  return trials > first ? (trials - first + count - 1) / count : 0;
}

Shard parse_shard(const std::string& text) {
  const std::string expected = "--shard: expected K/M with 1 <= K <= M <= 100000, got '" + text + "'";
  const auto slash = text.find('/');
  require_input(slash != std::string::npos, expected);
  auto number = [&](std::string_view digits) {
    int value = 0;
    const auto [end, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), value);
    require_input(!digits.empty() && ec == std::errc() && end == digits.data() + digits.size() && digits[0] != '+', expected);
    return value;
  };
  Shard s;
  s.index = number(std::string_view(text).substr(0, slash));
  s.count = number(std::string_view(text).substr(slash + 1));
  require_input(s.index >= 1 && s.index <= s.count && s.count <= 100000, expected);
  return s;
}

std::vector<SceneFile> scene_files(const TrialContext& context, std::string_view scene_yaml) {
  const Scene& scene = context.scene;
  std::vector<SceneFile> files;
  auto add = [&](std::string role, const std::filesystem::path& path) {
    files.push_back(SceneFile{std::move(role), path.string(), sha256_file(path)});
  };
  const std::string scene_path = scene.source.empty() ? std::string("(embedded default)") : scene.source.string();
  if (!scene_yaml.empty())
    files.push_back(SceneFile{"scene", scene_path, sha256_hex(scene_yaml)});
  else
    add("scene", scene.source);
  if (!scene.bin.mesh.empty()) add("bin.mesh", scene.bin.mesh);
  for (std::size_t i = 0; i < scene.objects.size(); ++i) {
    const std::string role = "objects[" + std::to_string(i) + "].model";
    const std::filesystem::path& model = scene.objects[i].model;
    add(role, model);
    const ModelFileSpec spec = read_model_spec(model);
    const std::filesystem::path base = model.parent_path();
    add(role + ".mesh", base / spec.mesh);
    for (std::size_t k = 0; k < spec.convex_parts.size(); ++k)
      add(role + ".convex_parts[" + std::to_string(k) + "]", base / spec.convex_parts[k]);
  }
  if (context.robot) {
    add("planning.robot", context.robot->source);
    std::set<std::string> seen;
    int k = 0;
    for (const auto& link : context.robot->links)
      for (const auto& shape : link.shapes)
        if (shape.kind == planning::LinkShape::Kind::kMesh && seen.insert(shape.mesh_file.string()).second)
          add("planning.robot.mesh[" + std::to_string(k++) + "]", shape.mesh_file);
  }
  return files;
}

std::string scene_hash(const std::vector<SceneFile>& files) {
  Sha256 h;
  for (const auto& f : files) {
    h.update(f.role);
    h.update("\t");
    h.update(f.sha256);
    h.update("\n");
  }
  return h.hex();
}

Json manifest_to_json(const Manifest& m) {
  Json files = Json::array();
  for (const auto& f : m.scene_files) files.push_back(Json{{"role", f.role}, {"path", f.path}, {"sha256", f.sha256}});
  const long long count = m.shard.size(m.trials);
  return Json{{"binpick", m.binpick_version},
              {"scene", m.scene},
              {"scene_name", m.scene_name},
              {"scene_hash", m.scene_hash},
              {"scene_files", files},
              {"seed", m.seed},
              {"condition", m.condition},
              {"mode", m.mode},
              {"trials", m.trials},
              {"shard", {{"index", m.shard.index}, {"count", m.shard.count}}},
              // The indices written out in full would be N/M numbers; they are first + j * step, j < count.
              {"indices", {{"first", m.shard.index - 1}, {"step", m.shard.count}, {"count", count}}}};
}

Manifest read_manifest(const std::filesystem::path& run_json) {
  require_input(std::filesystem::exists(run_json), run_json.string() + ": not found (not a folder written by binpick trials)");
  Json j;
  try {
    j = Json::parse(read_text_file(run_json));
  } catch (const Json::exception& e) {
    throw InputError(run_json.string() + ": not valid JSON (" + e.what() + ")");
  }
  const std::string where = run_json.string() + ": ";
  try {
    Manifest m;
    m.binpick_version = j.at("binpick").get<std::string>();
    m.scene = j.at("scene").get<std::string>();
    m.scene_name = j.at("scene_name").get<std::string>();
    m.scene_hash = j.at("scene_hash").get<std::string>();
    for (const auto& f : j.at("scene_files"))
      m.scene_files.push_back(
          SceneFile{f.at("role").get<std::string>(), f.at("path").get<std::string>(), f.at("sha256").get<std::string>()});
    m.seed = j.at("seed").get<std::uint64_t>();
    m.condition = j.at("condition").get<std::string>();
    // Runs written before execution modes existed were kinematic.
    m.mode = j.value("mode", std::string("kinematic"));
    m.trials = j.at("trials").get<long long>();
    m.shard.index = j.at("shard").at("index").get<int>();
    m.shard.count = j.at("shard").at("count").get<int>();
    require_input(m.trials >= 1 && m.shard.count >= 1 && m.shard.index >= 1 && m.shard.index <= m.shard.count,
                  where + "trials or shard out of range");
    const Json& ix = j.at("indices");
    require_input(ix.at("first").get<long long>() == m.shard.index - 1 && ix.at("step").get<long long>() == m.shard.count &&
                      ix.at("count").get<long long>() == m.shard.size(m.trials),
                  where + "key 'indices' does not match shard " + std::to_string(m.shard.index) + "/" +
                      std::to_string(m.shard.count) + " of " + std::to_string(m.trials) + " trials");
    return m;
  } catch (const Json::exception& e) {
    throw InputError(where + "not a binpick " BINPICK_VERSION " manifest (" + e.what() + ")");
  }
}

std::string manifest_difference(const Manifest& have, const Manifest& want, bool with_shard) {
  auto differ = [](const char* key, const auto& a, const auto& b) {
    std::ostringstream os;
    os << key << " " << a << " against " << b;
    return os.str();
  };
  if (have.binpick_version != want.binpick_version) return differ("binpick", have.binpick_version, want.binpick_version);
  if (have.scene_hash != want.scene_hash) {
    // Name the first file whose content (or presence) differs, so the user sees what was edited.
    for (const auto& f : want.scene_files) {
      const SceneFile* old = nullptr;
      for (const auto& g : have.scene_files)
        if (g.role == f.role) old = &g;
      if (!old) return "scene hash (" + f.role + " " + f.path + " is new)";
      if (old->sha256 != f.sha256) return "scene hash (" + f.role + " " + f.path + " changed)";
    }
    for (const auto& g : have.scene_files) {
      bool found = false;
      for (const auto& f : want.scene_files) found = found || f.role == g.role;
      if (!found) return "scene hash (" + g.role + " " + g.path + " is gone)";
    }
    return differ("scene hash", have.scene_hash.substr(0, 12), want.scene_hash.substr(0, 12));
  }
  if (have.seed != want.seed) return differ("seed", have.seed, want.seed);
  if (have.condition != want.condition) return differ("condition", have.condition, want.condition);
  if (have.mode != want.mode) return differ("mode", have.mode, want.mode);
  if (have.trials != want.trials) return differ("trials", have.trials, want.trials);
  if (have.shard.count != want.shard.count) return differ("shard count", have.shard.count, want.shard.count);
  if (with_shard && have.shard.index != want.shard.index) return differ("shard", have.shard.index, want.shard.index);
  return {};
}

}  // namespace binpick::app
