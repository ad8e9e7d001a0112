// lcdr-viewer: the live 3D view in a browser. All logic is in lcdr/viewer/viewer_app.h (usage
// and exit codes there and in --help).
#include <iostream>
#include <string>
#include <vector>

#include "lcdr/viewer/viewer_app.h"

int main(int argc, char** argv) {
  const std::vector<std::string> args(argv, argv + argc);
  return lcdr::viewer::run(args, std::cout, std::cerr);
}
