#include "core/run_spec.h"

#include "core/text.h"

namespace clothcmp {
namespace {

using nlohmann::json;

[[noreturn]] void fail(const std::string& origin, const std::string& what) {
  throw BadInput(origin + ": " + what);
}

// A value as typed: JSON when it parses, else the text itself.
json value_of(const std::string& text) {
  json value = json::parse(text, nullptr, false);
  if (value.is_discarded()) return json(text);
  return value;
}

// "/cloth/ks" = v as the merge patch {"cloth": {"ks": v}}.
void add_override(json& patch, const std::string& pointer, json value, const std::string& origin) {
  json* node = &patch;
  std::size_t begin = 1;
  while (true) {
    const std::size_t slash = pointer.find('/', begin);
    const std::string key = pointer.substr(begin, slash - begin);
    if (key.empty())
      fail(origin, "scene override \"" + pointer + "\": expected a path like /cloth/ks");
    if (slash == std::string::npos) {
      (*node)[key] = std::move(value);
      return;
    }
    json& child = (*node)[key];
    if (!child.is_object()) child = json::object();
    node = &child;
    begin = slash + 1;
  }
}

std::string value_text(const json& value) {
  return value.is_string() ? value.get<std::string>() : value.dump();
}

// The patch's leaves as (path, value) in key order, paths written /a/b.
void leaves(const json& patch, const std::string& prefix,
            std::vector<std::pair<std::string, json>>& out) {
  for (auto it = patch.begin(); it != patch.end(); ++it) {
    const std::string path = prefix + "/" + it.key();
    if (it->is_object() && !it->empty()) {
      leaves(*it, path, out);
    } else {
      out.emplace_back(path, *it);
    }
  }
}

}  // namespace

RunSpec parse_run_spec(const std::string& text, const std::string& origin) {
  RunSpec spec;
  spec.origin = origin;
  std::size_t begin = 0;
  bool first = true;
  while (begin <= text.size()) {
    std::size_t end = text.find(':', begin);
    // A JSON value may hold ':' (a quoted string); an option ends at the next ':KEY='.
    if (!first) {
      while (end != std::string::npos) {
        const std::size_t eq = text.find('=', end + 1);
        const std::size_t next = text.find(':', end + 1);
        if (eq != std::string::npos && (next == std::string::npos || eq < next)) break;
        end = text.find(':', end + 1);
      }
    }
    const std::string part = text.substr(begin, end == std::string::npos ? end : end - begin);
    if (first) {
      if (part.empty()) fail(origin, "\"" + text + "\": expected SOLVER[:KEY=VALUE]...");
      spec.solver = part;
      first = false;
    } else {
      const std::size_t eq = part.find('=');
      if (eq == std::string::npos || eq == 0) {
        fail(origin, "\"" + part + "\" in \"" + text + "\": expected KEY=VALUE");
      }
      const std::string key = part.substr(0, eq);
      const std::string value = part.substr(eq + 1);
      if (key == "label") {
        spec.label = value;
      } else if (key.front() == '/') {
        add_override(spec.scene_patch, key, value_of(value), origin);
      } else {
        spec.options.emplace_back(key, value_of(value));
      }
    }
    if (end == std::string::npos) break;
    begin = end + 1;
  }
  if (!spec.label.empty() && !valid_label(spec.label)) {
    fail(origin, "label \"" + spec.label +
                     "\": expected 1 to 120 characters of A-Z a-z 0-9 . _ - + = :, not "
                     "starting with . or -");
  }
  return spec;
}

RunSpec run_spec_from_json(const json& entry, const std::string& origin) {
  if (entry.is_string()) return parse_run_spec(entry.get<std::string>(), origin);
  if (!entry.is_object()) {
    fail(origin, "expected \"SOLVER:KEY=VALUE...\" or an object with \"solver\"");
  }
  RunSpec spec;
  spec.origin = origin;
  for (auto it = entry.begin(); it != entry.end(); ++it) {
    const std::string& key = it.key();
    if (key == "solver" && it->is_string()) {
      spec.solver = it->get<std::string>();
    } else if (key == "label" && it->is_string()) {
      spec.label = it->get<std::string>();
    } else if (key == "options" && it->is_object()) {
      for (auto option = it->begin(); option != it->end(); ++option) {
        spec.options.emplace_back(option.key(), *option);
      }
    } else if (key == "scene" && it->is_object()) {
      spec.scene_patch = *it;
    } else {
      fail(origin + "/" + key,
           "expected \"solver\" (text), \"label\" (text), \"options\" (object) or \"scene\" "
           "(object)");
    }
  }
  if (spec.solver.empty()) fail(origin + "/solver", "expected the solver's name");
  if (!spec.label.empty() && !valid_label(spec.label)) {
    fail(origin + "/label",
         "expected 1 to 120 characters of A-Z a-z 0-9 . _ - + = :, not "
         "starting with . or -");
  }
  return spec;
}

std::string automatic_label(const RunSpec& spec) {
  std::string label = spec.solver;
  for (const auto& [key, value] : spec.options) label += ":" + key + "=" + value_text(value);
  std::vector<std::pair<std::string, json>> overrides;
  leaves(spec.scene_patch, "", overrides);
  for (const auto& [path, value] : overrides) {
    label += ":" + path.substr(1) + "=" + value_text(value);
  }
  for (char& c : label) {
    const bool plain = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                       c == '.' || c == '_' || c == '-' || c == '+' || c == '=' || c == ':';
    if (c == '/') {
      c = '.';
    } else if (!plain) {
      c = '_';
    }
  }
  if (label.size() > 120) label.resize(120);
  return label;
}

std::string to_text(const RunSpec& spec) {
  std::string text = spec.solver;
  for (const auto& [key, value] : spec.options) text += ":" + key + "=" + value_text(value);
  std::vector<std::pair<std::string, json>> overrides;
  leaves(spec.scene_patch, "", overrides);
  for (const auto& [path, value] : overrides) text += ":" + path + "=" + value.dump();
  if (!spec.label.empty() && spec.label != automatic_label(spec)) text += ":label=" + spec.label;
  return text;
}

bool valid_label(const std::string& label) {
  if (label.empty() || label.size() > 120 || label.front() == '.' || label.front() == '-') {
    return false;
  }
  for (const char c : label) {
    const bool plain = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                       c == '.' || c == '_' || c == '-' || c == '+' || c == '=' || c == ':';
    if (!plain) return false;
  }
  return true;
}

}  // namespace clothcmp
