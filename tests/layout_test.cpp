// The source tree's layering: every project include points down the graph that
// compare/CMakeLists.txt declares (a folder includes only itself and the folders its
// library links), the solver and core code never include compare/, and no header
// includes itself through others.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <functional>
#include <map>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "tests/test_files.h"

namespace {

namespace fs = std::filesystem;

// folder -> the compare/ folders it may include (itself and everything it links, directly
// or through others).
using FolderGraph = std::map<std::string, std::set<std::string>>;

// "figures:|draw:|run:figures|..." as compare/CMakeLists.txt records it.
FolderGraph parse_graph(const std::string& text) {
  std::map<std::string, std::vector<std::string>> direct;
  std::stringstream rows(text);
  std::string row;
  while (std::getline(rows, row, '|')) {
    const std::size_t colon = row.find(':');
    std::vector<std::string>& deps = direct[row.substr(0, colon)];
    std::stringstream list(row.substr(colon + 1));
    std::string dep;
    while (std::getline(list, dep, ',')) deps.push_back(dep);
  }
  FolderGraph closure;
  std::function<void(const std::string&, std::set<std::string>&)> reach =
      [&](const std::string& folder, std::set<std::string>& out) {
        if (!out.insert(folder).second) return;
        for (const std::string& dep : direct[folder]) reach(dep, out);
      };
  for (const auto& [folder, deps] : direct) reach(folder, closure[folder]);
  return closure;
}

struct SourceFile {
  std::string path;                   // relative to the repository root
  std::vector<std::string> includes;  // the project's own ("dir/file.h")
};

std::vector<std::string> project_includes(const std::string& text) {
  static const std::regex include(R"re(^\s*#\s*include\s*"([a-z_]+/[^"]+)")re");
  std::vector<std::string> out;
  std::stringstream lines(text);
  std::string line;
  std::smatch m;
  while (std::getline(lines, line)) {
    if (std::regex_search(line, m, include)) out.push_back(m[1]);
  }
  return out;
}

// The first path component after "compare/", or "" when `path` is not in a compare folder.
std::string compare_folder(const std::string& path) {
  if (path.rfind("compare/", 0) != 0) return {};
  const std::size_t slash = path.find('/', 8);
  return slash == std::string::npos ? std::string("(flat)") : path.substr(8, slash - 8);
}

// One line per include that points up or sideways.
std::vector<std::string> layering_violations(const std::vector<SourceFile>& files,
                                             const FolderGraph& graph) {
  // What the code outside compare/ may include, by its top folder.
  const std::map<std::string, std::set<std::string>> lower = {
      {"core", {"core"}},
      {"mycloth", {"core", "mycloth"}},
      {"bullet_ref", {"core", "mycloth", "bullet_ref"}},
  };
  std::vector<std::string> out;
  for (const SourceFile& file : files) {
    const std::string top = file.path.substr(0, file.path.find('/'));
    const std::string folder = compare_folder(file.path);
    if (folder == "(flat)") {
      out.push_back(file.path + ": source files belong in a compare/ sub-folder");
      continue;
    }
    for (const std::string& inc : file.includes) {
      const std::string inc_top = inc.substr(0, inc.find('/'));
      if (lower.count(top)) {
        if (!lower.at(top).count(inc_top)) out.push_back(file.path + " includes " + inc);
        continue;
      }
      if (folder.empty() || inc_top != "compare") continue;
      const auto allowed = graph.find(folder);
      const std::string inc_folder = compare_folder(inc);
      if (allowed == graph.end() || !allowed->second.count(inc_folder)) {
        out.push_back(file.path + " (folder " + folder + ") includes " + inc +
                      ", which its library does not link");
      }
    }
  }
  return out;
}

// The first include cycle found, as "a -> b -> a", or "".
std::string include_cycle(const std::vector<SourceFile>& files) {
  std::map<std::string, const SourceFile*> by_path;
  for (const SourceFile& file : files) by_path[file.path] = &file;
  std::map<std::string, int> state;  // 1 on the stack, 2 done
  std::vector<std::string> stack;
  std::string found;
  std::function<void(const std::string&)> visit = [&](const std::string& path) {
    state[path] = 1;
    stack.push_back(path);
    const auto it = by_path.find(path);
    if (it != by_path.end()) {
      for (const std::string& inc : it->second->includes) {
        if (!found.empty()) break;
        if (state[inc] == 1) {
          const auto from = std::find(stack.begin(), stack.end(), inc);
          for (auto s = from; s != stack.end(); ++s) found += *s + " -> ";
          found += inc;
        } else if (state[inc] == 0) {
          visit(inc);
        }
      }
    }
    stack.pop_back();
    state[path] = 2;
  };
  for (const SourceFile& file : files) {
    if (found.empty() && state[file.path] == 0) visit(file.path);
  }
  return found;
}

std::vector<SourceFile> project_sources() {
  const fs::path root = CLOTHCMP_SOURCE_DIR;
  std::vector<SourceFile> files;
  for (const char* top : {"core", "mycloth", "bullet_ref", "compare"}) {
    for (const auto& entry : fs::recursive_directory_iterator(root / top)) {
      const std::string ext = entry.path().extension().string();
      if (!entry.is_regular_file() || (ext != ".h" && ext != ".cpp")) continue;
      files.push_back({fs::relative(entry.path(), root).generic_string(),
                       project_includes(test_files::read_text(entry.path()))});
    }
  }
  std::sort(files.begin(), files.end(),
            [](const SourceFile& a, const SourceFile& b) { return a.path < b.path; });
  return files;
}

std::string joined(const std::vector<std::string>& lines) {
  std::string out;
  for (const std::string& line : lines) out += line + "\n";
  return out;
}

TEST(Layout, EveryIncludePointsDownTheLinkGraph) {
  const FolderGraph graph = parse_graph(CLOTHCMP_FOLDER_GRAPH);
  ASSERT_TRUE(graph.count("run") && graph.count("cli")) << CLOTHCMP_FOLDER_GRAPH;
  const std::vector<SourceFile> files = project_sources();
  ASSERT_GT(files.size(), 100u);
  const std::vector<std::string> bad = layering_violations(files, graph);
  EXPECT_TRUE(bad.empty()) << joined(bad);
}

TEST(Layout, NoIncludeLoop) {
  const std::string cycle = include_cycle(project_sources());
  EXPECT_EQ(cycle, "");
}

// The checks themselves find what they are for.
TEST(Layout, ChecksCatchAnUpwardIncludeAndALoop) {
  const FolderGraph graph = parse_graph("draw:|run:|comparison:run,draw|verdict:comparison");
  EXPECT_TRUE(graph.at("verdict").count("draw"));  // through comparison
  EXPECT_FALSE(graph.at("run").count("draw"));
  const std::vector<SourceFile> files = {
      {"compare/run/run.cpp", {"compare/comparison/compare.h", "core/model.h"}},
      {"compare/verdict/refinement.cpp", {"compare/draw/html.h"}},
      {"core/scene.cpp", {"mycloth/mycloth.h"}},
      {"compare/loose.cpp", {}},
      {"compare/draw/font.h", {"compare/draw/render.h"}},
      {"compare/draw/render.h", {"compare/draw/font.h"}},
  };
  const std::vector<std::string> bad = layering_violations(files, graph);
  ASSERT_EQ(bad.size(), 3u) << joined(bad);
  EXPECT_NE(bad[0].find("compare/run/run.cpp"), std::string::npos);
  EXPECT_NE(bad[1].find("core/scene.cpp"), std::string::npos);
  EXPECT_NE(bad[2].find("compare/loose.cpp"), std::string::npos);
  EXPECT_EQ(include_cycle(files),
            "compare/draw/font.h -> compare/draw/render.h -> compare/draw/font.h");
}

}  // namespace
