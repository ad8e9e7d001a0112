#include "lcdr/cli/args.h"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>

namespace lcdr::cli {
namespace {

bool isBlank(char c) { return c == ' ' || c == '\t'; }

std::string trim(const std::string& s) {
  std::size_t b = 0;
  std::size_t e = s.size();
  while (b < e && isBlank(s[b])) ++b;
  while (e > b && isBlank(s[e - 1])) --e;
  return s.substr(b, e - b);
}

// `where` is appended to messages: "" for a single number, " (value 2 of 3 in "...")"
// for a list element.
double parseOne(const std::string& raw, const std::string& option, const std::string& where) {
  const std::string text = trim(raw);
  if (text.empty()) throw ArgumentError(option + ": empty value" + where);
  errno = 0;
  char* end = nullptr;
  const double value = std::strtod(text.c_str(), &end);
  if (end == text.c_str() || *end != '\0') {
    throw ArgumentError(option + ": \"" + text + "\" is not a number" + where);
  }
  if (std::isnan(value)) throw ArgumentError(option + ": NaN is not allowed" + where);
  if (std::isinf(value)) {
    throw ArgumentError(option + ": \"" + text + "\" is not finite" +
                        (errno == ERANGE ? std::string(" (overflows a double)") : std::string()) +
                        where);
  }
  return value;   // an underflow (ERANGE with a tiny or zero result) is accepted
}

}  // namespace

double parseNumber(const std::string& text, const std::string& option) {
  if (text.find(',') != std::string::npos) {
    throw ArgumentError(option + ": expected one number, got \"" + text + "\"");
  }
  return parseOne(text, option, "");
}

std::vector<double> parseNumberList(const std::string& text, int count,
                                    const std::string& option, const std::string& format) {
  const std::string expected = "expected " + std::to_string(count) +
                               " comma-separated numbers " + format;
  if (trim(text).empty()) throw ArgumentError(option + ": " + expected + ", got an empty string");

  std::vector<std::string> parts;
  std::size_t start = 0;
  for (;;) {
    const std::size_t comma = text.find(',', start);
    parts.push_back(text.substr(start, comma == std::string::npos ? std::string::npos : comma - start));
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  if (static_cast<int>(parts.size()) != count) {
    throw ArgumentError(option + ": " + expected + ", got " + std::to_string(parts.size()) +
                        (parts.size() == 1 ? " value" : " values") + " in \"" + text + "\"");
  }
  std::vector<double> values;
  values.reserve(parts.size());
  for (std::size_t i = 0; i < parts.size(); ++i) {
    const std::string where = " (value " + std::to_string(i + 1) + " of " +
                              std::to_string(count) + " in \"" + text + "\"; " + expected + ")";
    values.push_back(parseOne(parts[i], option, where));
  }
  return values;
}

Eigen::Vector3d parseVector3(const std::string& text, const std::string& option) {
  const std::vector<double> v = parseNumberList(text, 3, option, "X,Y,Z");
  return Eigen::Vector3d(v[0], v[1], v[2]);
}

double requireFinite(double value, const std::string& option, double min_value) {
  if (!std::isfinite(value) || value < min_value) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%g", value);
    char lo[64];
    std::snprintf(lo, sizeof lo, "%g", min_value);
    throw ArgumentError(option + " must be a finite number >= " + lo + ", got " + buf);
  }
  return value;
}

}  // namespace lcdr::cli
