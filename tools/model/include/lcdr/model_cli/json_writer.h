// A small JSON writer for lcdr-model's output (no JSON library is a dependency).
//
// Numbers are printed with "%.17g" in the "C" locale, which round-trips every double
// exactly (strtod of the text gives back the same bits). JSON has no NaN or infinity:
// a non-finite number is written as null, so the output is always valid JSON (the
// commands check their results and report a failure instead of relying on this).
//
// Layout: each member of an object on its own line; arrays on one line unless they
// hold arrays or objects, e.g.
//   {
//     "position": [0, 0, -0.40000000000000002],
//     "unit_vectors": [
//       [0.1, 0.2, 0.3],
//       ...
//     ]
//   }
// Misuse (a value without a key in an object, unbalanced end*) throws std::logic_error.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace lcdr::model_cli {

/// "%.17g" of a finite double, "null" otherwise.
std::string formatNumber(double value);

/// The shortest "%.{1..17}g" text that reads back as `value` (for messages and titles,
/// e.g. "1e-05" rather than "1.0000000000000001e-05"); "nan", "inf", "-inf" otherwise.
std::string shortestNumber(double value);

/// The JSON string literal for `text`, quoted and escaped.
std::string quoteString(const std::string& text);

class JsonWriter {
 public:
  JsonWriter& beginObject();
  JsonWriter& endObject();
  JsonWriter& beginArray();
  JsonWriter& endArray();
  /// The key of the next member of the enclosing object.
  JsonWriter& key(const std::string& name);

  JsonWriter& value(double v);
  JsonWriter& value(int v);
  JsonWriter& value(bool v);
  JsonWriter& value(const std::string& v);
  JsonWriter& value(const char* v) { return value(std::string(v)); }
  JsonWriter& null();
  /// An array of numbers.
  JsonWriter& value(const Eigen::VectorXd& v);
  JsonWriter& value(const std::vector<int>& v);

  /// The document; throws std::logic_error if it is not complete.
  std::string str() const;

 private:
  struct Frame {
    bool is_object = false;
    int count = 0;            // elements written so far
    bool expect_value = false;  // object: a key has been written
    bool multiline = false;   // array: holds containers, one per line
  };
  // Writes what goes before an element (comma, newline, indentation).
  void beforeValue(bool is_container);
  void newline(std::size_t depth);

  std::string out_;
  std::vector<Frame> stack_;
  bool done_ = false;
};

}  // namespace lcdr::model_cli
