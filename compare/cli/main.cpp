// clothcmp: validate a cloth solver against Bullet on the same scene. One file per
// command in compare/cli/; exit codes in command.h.
#include <string>
#include <vector>

#include "compare/cli/command.h"
#include "compare/cli/usage_errors.h"
#include "core/run_files.h"

int main(int argc, char** argv) {
  clothcmp::install_temporary_cleanup();
  using namespace clothcmp::cli;
  CLI::App app{"clothcmp: validate a cloth solver against Bullet on the same scene"};
  app.require_subcommand(1);
  GlobalFlags flags;
  add_quiet_flag(&app, flags, "No progress bars or summaries");

  const std::vector<Command> commands = {add_run(app, flags),    add_compare(app, flags),
                                         add_render(app, flags), add_solvers(app, flags),
                                         add_sweep(app, flags),  add_stability(app, flags),
                                         add_regress(app, flags)};
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& help) {
    return app.exit(help);
  } catch (const CLI::CallForAllHelp& help) {
    return app.exit(help);
  } catch (const CLI::ParseError& error) {
    return bad_input(usage_error_line(app, error, std::vector<std::string>(argv + 1, argv + argc)));
  }
  for (const Command& command : commands) {
    if (command.app->parsed()) return guarded(command.run);
  }
  return bad_input("expected a subcommand");
}
