#include "lcdr/model_cli/json_writer.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <stdexcept>

namespace lcdr::model_cli {

std::string formatNumber(double value) {
  if (!std::isfinite(value)) return "null";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", value);
  return buf;
}

std::string shortestNumber(double value) {
  if (std::isnan(value)) return "nan";
  if (std::isinf(value)) return value > 0 ? "inf" : "-inf";
  char buf[32];
  int precision = 1;
  for (; precision < 17; ++precision) {
    std::snprintf(buf, sizeof buf, "%.*g", precision, value);
    if (std::strtod(buf, nullptr) == value) break;
  }
  // Keep the integer digits of numbers below 1e17 ("20", not "2e+01").
  if (value != 0.0) {
    const int exponent = static_cast<int>(std::floor(std::log10(std::abs(value))));
    if (exponent >= precision && exponent < 17) precision = exponent + 1;
  }
  std::snprintf(buf, sizeof buf, "%.*g", precision, value);
  return buf;
}

std::string quoteString(const std::string& text) {
  std::string s = "\"";
  for (const char c : text) {
    switch (c) {
      case '"': s += "\\\""; break;
      case '\\': s += "\\\\"; break;
      case '\n': s += "\\n"; break;
      case '\r': s += "\\r"; break;
      case '\t': s += "\\t"; break;
      default:
        if (static_cast<unsigned char>(c) < 0x20) {
          char buf[8];
          std::snprintf(buf, sizeof buf, "\\u%04x", static_cast<unsigned>(static_cast<unsigned char>(c)));
          s += buf;
        } else {
          s += c;   // UTF-8 passes through unchanged
        }
    }
  }
  return s + "\"";
}

void JsonWriter::newline(std::size_t depth) {
  out_ += '\n';
  out_.append(2 * depth, ' ');
}

void JsonWriter::beforeValue(bool is_container) {
  if (done_) throw std::logic_error("JsonWriter: value after the end of the document");
  if (stack_.empty()) return;   // the root
  Frame& f = stack_.back();
  if (f.is_object) {
    if (!f.expect_value) throw std::logic_error("JsonWriter: object member without a key");
    f.expect_value = false;
    return;   // key() wrote the separator
  }
  if (is_container) f.multiline = true;
  if (f.count > 0) out_ += ',';
  if (f.multiline) {
    newline(stack_.size());
  } else if (f.count > 0) {
    out_ += ' ';
  }
  ++f.count;
}

JsonWriter& JsonWriter::key(const std::string& name) {
  if (stack_.empty() || !stack_.back().is_object || stack_.back().expect_value) {
    throw std::logic_error("JsonWriter: key \"" + name + "\" outside an object or twice");
  }
  Frame& f = stack_.back();
  if (f.count > 0) out_ += ',';
  newline(stack_.size());
  out_ += quoteString(name);
  out_ += ": ";
  ++f.count;
  f.expect_value = true;
  return *this;
}

JsonWriter& JsonWriter::beginObject() {
  beforeValue(true);
  out_ += '{';
  stack_.push_back(Frame{true, 0, false, true});
  return *this;
}

JsonWriter& JsonWriter::endObject() {
  if (stack_.empty() || !stack_.back().is_object || stack_.back().expect_value) {
    throw std::logic_error("JsonWriter: unbalanced endObject");
  }
  const bool empty = stack_.back().count == 0;
  stack_.pop_back();
  if (!empty) newline(stack_.size());
  out_ += '}';
  if (stack_.empty()) done_ = true;
  return *this;
}

JsonWriter& JsonWriter::beginArray() {
  beforeValue(true);
  out_ += '[';
  stack_.push_back(Frame{false, 0, false, false});
  return *this;
}

JsonWriter& JsonWriter::endArray() {
  if (stack_.empty() || stack_.back().is_object) throw std::logic_error("JsonWriter: unbalanced endArray");
  const bool multiline = stack_.back().multiline;
  stack_.pop_back();
  if (multiline) newline(stack_.size());
  out_ += ']';
  if (stack_.empty()) done_ = true;
  return *this;
}

JsonWriter& JsonWriter::value(double v) {
  beforeValue(false);
  out_ += formatNumber(v);
  if (stack_.empty()) done_ = true;
  return *this;
}

JsonWriter& JsonWriter::value(int v) {
  beforeValue(false);
  out_ += std::to_string(v);
  if (stack_.empty()) done_ = true;
  return *this;
}

JsonWriter& JsonWriter::value(bool v) {
  beforeValue(false);
  out_ += v ? "true" : "false";
  if (stack_.empty()) done_ = true;
  return *this;
}

JsonWriter& JsonWriter::value(const std::string& v) {
  beforeValue(false);
  out_ += quoteString(v);
  if (stack_.empty()) done_ = true;
  return *this;
}

JsonWriter& JsonWriter::null() {
  beforeValue(false);
  out_ += "null";
  if (stack_.empty()) done_ = true;
  return *this;
}

JsonWriter& JsonWriter::value(const Eigen::VectorXd& v) {
  beginArray();
  for (Eigen::Index i = 0; i < v.size(); ++i) value(v[i]);
  return endArray();
}

JsonWriter& JsonWriter::value(const std::vector<int>& v) {
  beginArray();
  for (const int i : v) value(i);
  return endArray();
}

std::string JsonWriter::str() const {
  if (!done_) throw std::logic_error("JsonWriter: incomplete document");
  return out_;
}

}  // namespace lcdr::model_cli
