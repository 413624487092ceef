#include "compare/sweep/plan.h"

#include <algorithm>
#include <cstdio>
#include <string_view>

#include "core/json_input.h"
#include "core/text.h"

namespace clothcmp {

std::string shell_quote(const std::string& word) {
  const bool safe = !word.empty() && std::all_of(word.begin(), word.end(), [](char c) {
    return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') ||
           std::string_view("_-./=+,@%").find(c) != std::string_view::npos;
  });
  if (safe) return word;
  std::string out = "'";
  for (char c : word) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

void refuse_control_characters(const std::string& word, const std::string& source) {
  const auto control = std::find_if(word.begin(), word.end(), [](char c) {
    return static_cast<unsigned char>(c) < 0x20 || c == 0x7f;
  });
  if (control == word.end()) return;
  char code[8];
  std::snprintf(code, sizeof code, "0x%02x", static_cast<unsigned char>(*control));
  throw BadInput(source + ": \"" + one_line(word) + "\" holds the control character " + code +
                 "; a plan is read one job per line (GNU parallel), so its paths and labels "
                 "may hold no control character");
}

std::string plan_text(const std::string& binary, const std::filesystem::path& scene_file,
                      const SweepGrid& grid, const std::filesystem::path& runs_dir,
                      const std::string& output_flag) {
  refuse_control_characters(binary, "the clothcmp binary's path");
  refuse_control_characters(scene_file.string(), output_flag);
  refuse_control_characters(runs_dir.string(), output_flag);
  std::string text;
  for (const SweepRun& run : grid.runs) {
    const std::vector<std::string> words = {binary,
                                            "run",
                                            scene_file.string(),
                                            "--solver",
                                            to_text(run.spec),
                                            "-o",
                                            (runs_dir / run.spec.label).string(),
                                            "-q"};
    const std::string run_name =
        (run.spec.origin.empty() ? "" : run.spec.origin + ": ") + "run " + one_line(run.spec.label);
    refuse_control_characters(words[4], run_name);
    refuse_control_characters(words[6], run_name + "'s directory");
    for (std::size_t k = 0; k < words.size(); ++k) text += (k ? " " : "") + shell_quote(words[k]);
    text += "\n";
  }
  return text;
}

std::vector<std::string> shell_split(const std::string& line) {
  std::vector<std::string> words;
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && line[i] == ' ') ++i;
    if (i >= line.size()) break;
    std::string word;
    while (i < line.size() && line[i] != ' ') {
      const char c = line[i];
      if (c == '\'') {
        const std::size_t end = line.find('\'', i + 1);
        if (end == std::string::npos) throw BadInput("plan line: unterminated quote: " + line);
        word += line.substr(i + 1, end - i - 1);
        i = end + 1;
      } else if (c == '\\' && i + 1 < line.size() && line[i + 1] == '\'') {
        word += '\'';
        i += 2;
      } else if (std::string_view("\"$`\\!*?[]{}();&|<>~#\t\n").find(c) != std::string_view::npos) {
        throw BadInput(std::string("plan line: unexpected '") + c + "': " + line);
      } else {
        word += c;
        ++i;
      }
    }
    words.push_back(word);
  }
  return words;
}

}  // namespace clothcmp
