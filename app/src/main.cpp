// The binpick command-line interface.
#include "binpick/app/cli.hpp"

int main(int argc, char** argv) { return binpick::app::run_cli(argc, argv); }
