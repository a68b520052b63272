#include "app/cli.h"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>

namespace hydra::tools {

int RunCli(CLI::App* app, int argc, char** argv, const int* exit_code) {
  try {
    app->parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == static_cast<int>(CLI::ExitCodes::Success)) return app->exit(e);
    std::string name = app->get_name();
    if (app->get_subcommands().empty() && argc > 1 && argv[1][0] != '-') {
      std::fprintf(stderr, "%s: unknown command '%s' (see %s --help)\n", name.c_str(), argv[1],
                   name.c_str());
      return 2;
    }
    for (const CLI::App* sub : app->get_subcommands()) name += " " + sub->get_name();
    std::fprintf(stderr, "%s: %s (see %s --help)\n", name.c_str(), e.what(), name.c_str());
    return 2;
  }
  return *exit_code;
}

CLI::Validator FiniteNumber(double min) {
  char bound[32];
  std::snprintf(bound, sizeof bound, "%g", min);
  return CLI::Validator(
      [min, below = std::string(bound)](std::string& text) -> std::string {
        char* end = nullptr;
        errno = 0;
        const double v = std::strtod(text.c_str(), &end);
        if (end == text.c_str() || *end != '\0' || errno == ERANGE || !std::isfinite(v))
          return "'" + text + "' is not a finite number";
        if (v < min) return "'" + text + "' is below " + below;
        return "";
      },
      std::isfinite(min) ? "NUMBER >= " + std::string(bound) : "NUMBER");
}

}  // namespace hydra::tools
