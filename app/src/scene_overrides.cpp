// Scene keys set from the command line (`--set KEY=VALUE`), so a sweep varies one key of a scene
// without a file per point. The overrides edit the scene's YAML before it is validated, so they
// meet the same checks as the file (unknown keys, ranges).
#include "binpick/app/commands.hpp"
#include "binpick/app/default_scene.hpp"  // generated from scenes/default.yaml
#include "binpick/core/error.hpp"
#include "binpick/core/file_util.hpp"
#include "binpick/core/source_paths.hpp"

#include <yaml-cpp/yaml.h>

#include <cctype>

namespace binpick::app {
namespace {

/// One step of a key path: a mapping key, then any number of list indices ("objects[0]").
struct KeyStep {
  std::string key;
  std::vector<std::size_t> indices;
};

std::vector<KeyStep> parse_key(const std::string& key, const std::string& what) {
  const std::string expected = what + ": expected a key such as planning.box_inflation or objects[0].count";
  std::vector<KeyStep> steps;
  std::size_t i = 0;
  while (true) {
    KeyStep step;
    while (i < key.size() && key[i] != '.' && key[i] != '[') step.key += key[i++];
    require_input(!step.key.empty(), expected);
    while (i < key.size() && key[i] == '[') {
      const std::size_t close = key.find(']', i);
      require_input(close != std::string::npos && close > i + 1, expected);
      std::size_t index = 0;
      for (std::size_t k = i + 1; k < close; ++k) {
        require_input(std::isdigit(static_cast<unsigned char>(key[k])) != 0 && index < 1000000, expected);
        index = 10 * index + static_cast<std::size_t>(key[k] - '0');
      }
      step.indices.push_back(index);
      i = close + 1;
    }
    steps.push_back(step);
    if (i == key.size()) break;
    require_input(key[i] == '.', expected);
    ++i;
  }
  return steps;
}

void apply_override(YAML::Node& root, const std::string& assignment) {
  const std::string what = "--set '" + assignment + "'";
  const std::size_t eq = assignment.find('=');
  require_input(eq != std::string::npos && eq > 0, what + ": expected KEY=VALUE (e.g. recognition.low_threshold=3)");
  const std::vector<KeyStep> steps = parse_key(assignment.substr(0, eq), what);
  YAML::Node value;
  try {
    value = YAML::Load(assignment.substr(eq + 1));
  } catch (const YAML::Exception& e) {
    throw InputError(what + ": the value is not valid YAML (" + e.msg + ")");
  }
  // Node::reset re-points a handle; plain assignment would overwrite the node it refers to.
  YAML::Node node;
  node.reset(root);
  std::string path;
  for (std::size_t s = 0; s < steps.size(); ++s) {
    const KeyStep& step = steps[s];
    // A key the scene leaves out is created (and then validated like every key).
    require_input(!node.IsDefined() || node.IsMap() || node.IsNull(), what + ": '" + path + "' is not a mapping");
    path += (path.empty() ? "" : ".") + step.key;
    const bool last = s + 1 == steps.size();
    if (last && step.indices.empty()) {
      node[step.key] = value;
      return;
    }
    YAML::Node child = node[step.key];
    node.reset(child);
    for (std::size_t k = 0; k < step.indices.size(); ++k) {
      const std::size_t index = step.indices[k];
      require_input(node.IsSequence() && index < node.size(),
                    what + ": '" + path + "' is not a list with an entry " + std::to_string(index));
      if (last && k + 1 == step.indices.size()) {
        node[index] = value;
        return;
      }
      YAML::Node element = node[index];
      node.reset(element);
      path.append(1, '[').append(std::to_string(index)).append(1, ']');
    }
  }
}

}  // namespace

Scene load_scene_with_overrides(const std::string& path, const std::vector<std::string>& overrides, std::string* yaml_text) {
  // The scene itself first, so that its own errors keep their line numbers.
  const Scene base = load_scene_or_default(path);
  if (yaml_text != nullptr) *yaml_text = path.empty() ? std::string(kDefaultSceneYaml) : std::string();
  if (overrides.empty()) return base;
  const std::filesystem::path source =
      path.empty() ? std::filesystem::path(BINPICK_SOURCE_DIR) / "scenes/default.yaml" : std::filesystem::path(path);
  YAML::Node root = YAML::Load(path.empty() ? std::string(kDefaultSceneYaml) : read_text_file(source));
  std::string all;
  for (const std::string& o : overrides) {
    apply_override(root, o);
    all += (all.empty() ? "" : " ") + o;
  }
  YAML::Emitter out;
  out << root;
  if (yaml_text != nullptr) *yaml_text = out.c_str();
  try {
    return parse_scene(out.c_str(), source);
  } catch (const InputError& e) {
    // Line numbers would point into the edited text, not the file: name the overrides instead.
    std::string message = e.what();
    const std::string prefix = source.string();
    if (message.rfind(prefix, 0) == 0) {
      std::size_t p = prefix.size();
      if (p < message.size() && message[p] == ':') {
        ++p;
        while (p < message.size() && std::isdigit(static_cast<unsigned char>(message[p])) != 0) ++p;
        if (p < message.size() && message[p] == ':') ++p;
        while (p < message.size() && message[p] == ' ') ++p;
      }
      message = message.substr(p);
    }
    throw InputError(source.string() + " with --set " + all + ": " + message);
  }
}

}  // namespace binpick::app
