#include "app/CommandArgs.h"

#include "app/Config.h"

#include <cstdio>
#include <cstdlib>

namespace dpslam {

ConfigCommandArgs parseConfigCommandArgs(const Args& args, const std::string& command,
                                         const char* help) {
  const std::string see = " (see dpslam " + command + " --help)";
  ConfigCommandArgs r;
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    if (a == "--help" || a == "-h") {
      std::fputs(help, stdout);
      std::exit(0);
    } else if (a == "--set") {
      if (i + 1 >= args.size()) throw UserError("--set needs SECTION.key=value");
      r.overrides.push_back(args[++i]);
    } else if (a.rfind("--set=", 0) == 0) {
      r.overrides.push_back(a.substr(6));
    } else if (a == "--out") {
      if (i + 1 >= args.size()) throw UserError("--out needs a folder");
      r.out = args[++i];
      // Empty, it would be taken as "not given", and the outputs would go to [output] dir.
      if (r.out.empty()) throw UserError("--out '': the output folder may not be empty");
    } else if (a == "--log" && command == "rbpf") {
      if (i + 1 >= args.size()) throw UserError("--log needs a log file");
      r.log = args[++i];
      if (r.log.empty()) throw UserError("--log '': the log may not be empty");
    } else if (a.rfind("--", 0) == 0) {
      throw UserError("unknown option '" + a + "'" + see);
    } else if (r.config.empty()) {
      r.config = a;
    } else {
      throw UserError("unexpected argument '" + a + "' (one CONFIG.ini expected)");
    }
  }
  if (r.config.empty()) throw UserError("missing CONFIG.ini" + see);
  return r;
}

}  // namespace dpslam
