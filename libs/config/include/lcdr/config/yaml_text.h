// Writing the project's YAML files (a config from lcdr-calibrate, a robustness case from
// lcdr-sweep --monte-carlo) so that they read back exactly.
#pragma once

#include <string>

namespace lcdr::config {

/// `v` with max_digits10 significant digits: parsed back, the same double.
std::string yamlNumber(double v);

/// `text` as a YAML double-quoted scalar (backslash and double quote escaped; control
/// characters as \xNN), which any YAML reader returns unchanged.
std::string yamlQuoted(const std::string& text);

}  // namespace lcdr::config
