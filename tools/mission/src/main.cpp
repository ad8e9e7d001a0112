// lcdr-mission: sends one MISSION_REQUEST to lcdr-planner and waits for its PLANNER_STATUS.
// All logic is in lcdr/mission_cli/mission_cli.h (usage and exit codes there and in --help).
#include <iostream>
#include <string>
#include <vector>

#include "lcdr/mission_cli/mission_cli.h"

int main(int argc, char** argv) {
  const std::vector<std::string> args(argv, argv + argc);
  return lcdr::mission_cli::run(args, std::cout, std::cerr);
}
