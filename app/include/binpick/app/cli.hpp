// The `binpick` command line: subcommands, exit codes (0 ok, 2 bad input, 1 runtime failure).
#pragma once

namespace binpick::app {

/// Parses argv and runs the subcommand. Never throws: errors print one line and map to exit codes.
int run_cli(int argc, char** argv);

}  // namespace binpick::app
