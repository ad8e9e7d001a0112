// Parsing of the tools' numeric arguments ("X,Y,Z", "L1,...,L6", single numbers).
//
// The command line goes through CLI11 as plain strings; the numbers are parsed here so
// that every numeric argument follows one rule and one error format:
//   - values are separated by ',' (blanks around a value are allowed: "0, 0, -0.4");
//   - each value is a whole strtod number in the "C" locale (decimal, exponent or hex
//     floats); trailing characters ("1.5m"), empty values ("1,,2") and a wrong count
//     are errors;
//   - NaN and infinities are rejected, as are values that overflow a double.
// Every error is an ArgumentError whose message names the option, the offending value
// and what would be valid, e.g.
//   --pos: expected 3 comma-separated numbers X,Y,Z, got 2 values in "0,0".
#pragma once

#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace lcdr::cli {

/// A bad command-line argument: the tools exit with code 2.
class ArgumentError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

/// Parses one finite number. `option` names the argument in messages ("--z").
double parseNumber(const std::string& text, const std::string& option);

/// Parses exactly `count` comma-separated finite numbers. `format` describes them in
/// messages, e.g. "X,Y,Z".
std::vector<double> parseNumberList(const std::string& text, int count,
                                    const std::string& option, const std::string& format);

/// "X,Y,Z" as a vector, e.g. a position p_OM [m] or a force [N].
Eigen::Vector3d parseVector3(const std::string& text, const std::string& option);

/// Checks a number CLI11 already parsed: finite and >= min_value, else ArgumentError
/// naming the option ("--duration must be a finite number >= 0, got -1").
double requireFinite(double value, const std::string& option, double min_value);

}  // namespace lcdr::cli
