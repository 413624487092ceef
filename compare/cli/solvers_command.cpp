// `clothcmp solvers [SCENE]`: every solver and its options, with defaults (the scene's,
// or CS184's defaults without one), ranges and units.
#include <cstdio>
#include <memory>

#include "compare/cli/command.h"

namespace clothcmp::cli {

Command add_solvers(CLI::App& app, GlobalFlags& flags) {
  (void)flags;
  auto scene_path = std::make_shared<std::string>();
  CLI::App* cmd = app.add_subcommand(
      "solvers", "List every solver and its options (defaults, ranges, units) for a run spec");
  cmd->add_option("scene", *scene_path, "Scene whose values are the defaults (optional)");
  return {cmd, [scene_path] {
            SceneDef scene;
            if (!scene_path->empty()) scene = load_scene(*scene_path);
            std::fputs(describe_solvers(scene).c_str(), stdout);
            return kDone;
          }};
}

}  // namespace clothcmp::cli
