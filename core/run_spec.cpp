#include "core/run_spec.h"

#include "core/text.h"

namespace clothcmp {
namespace {

using nlohmann::json;

constexpr const char* kLabelRule =
    "expected 1 to 120 characters of A-Z a-z 0-9 . _ - + =, not starting with . or -";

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

// A value as typed: text as itself when it reads back as the same text, else as JSON.
std::string value_text(const json& value) {
  if (!value.is_string()) return value.dump();
  const std::string& text = value.get_ref<const std::string&>();
  const bool plain = !text.empty() && value_of(text) == value &&
                     text.find_first_of(":\"[]{}") == std::string::npos;
  return plain ? text : value.dump();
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

std::vector<std::string> split_outside_json(const std::string& text, char separator) {
  std::vector<std::string> parts(1);
  int depth = 0;
  bool in_string = false;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (in_string) {
      if (c == '\\' && i + 1 < text.size()) {
        parts.back() += c;
        parts.back() += text[++i];
        continue;
      }
      if (c == '"') in_string = false;
    } else if (c == '"') {
      in_string = true;
    } else if (c == '[' || c == '{') {
      ++depth;
    } else if ((c == ']' || c == '}') && depth > 0) {
      --depth;
    } else if (c == separator && depth == 0) {
      parts.emplace_back();
      continue;
    }
    parts.back() += c;
  }
  return parts;
}

int refine_levels(const json& value, const std::string& where) {
  if (!value.is_number_integer() || value.get<std::int64_t>() < 0 ||
      value.get<std::int64_t>() > kMaxRefineLevels) {
    throw BadInput(where + ": expected refinement levels, an integer from 0 to " +
                   std::to_string(kMaxRefineLevels) + ", got " + value.dump());
  }
  return value.get<int>();
}

RunSpec parse_run_spec(const std::string& text, const std::string& origin) {
  RunSpec spec;
  spec.origin = origin;
  const std::vector<std::string> parts = split_outside_json(text, ':');
  spec.solver = parts.front();
  if (spec.solver.empty()) fail(origin, "\"" + text + "\": expected SOLVER[:KEY=VALUE]...");
  bool labelled = false;
  for (std::size_t i = 1; i < parts.size(); ++i) {
    const std::string& part = parts[i];
    const std::size_t eq = part.find('=');
    if (eq == std::string::npos || eq == 0) {
      fail(origin, "\"" + part + "\" in \"" + text + "\": expected KEY=VALUE");
    }
    const std::string key = part.substr(0, eq);
    const std::string value = part.substr(eq + 1);
    if (key == "label") {
      spec.label = value;
      labelled = true;
    } else if (key == "refine") {
      spec.refine = refine_levels(value_of(value), origin + ": \"" + text + "\": refine");
    } else if (key.front() == '/') {
      add_override(spec.scene_patch, key, value_of(value), origin);
    } else {
      spec.options.emplace_back(key, value_of(value));
    }
  }
  if (labelled && !valid_label(spec.label)) {
    fail(origin, "label \"" + spec.label + "\": " + kLabelRule);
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
    } else if (key == "refine") {
      spec.refine = refine_levels(*it, origin + "/refine");
    } else {
      fail(origin + "/" + key,
           "expected \"solver\" (text), \"label\" (text), \"options\" (object), \"scene\" "
           "(object) or \"refine\" (0 to " +
               std::to_string(kMaxRefineLevels) + ")");
    }
  }
  if (spec.solver.empty()) fail(origin + "/solver", "expected the solver's name");
  if (entry.contains("label") && !valid_label(spec.label)) {
    fail(origin + "/label", "label \"" + spec.label + "\": " + kLabelRule);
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
  if (spec.refine >= 0) text += ":refine=" + std::to_string(spec.refine);
  return text;
}

bool valid_label(const std::string& label) {
  if (label.empty() || label.size() > 120 || label.front() == '.' || label.front() == '-') {
    return false;
  }
  for (const char c : label) {
    const bool plain = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                       c == '.' || c == '_' || c == '-' || c == '+' || c == '=';
    if (!plain) return false;
  }
  return true;
}

}  // namespace clothcmp
