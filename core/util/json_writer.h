// A minimal JSON writer (numbers, strings, arrays, objects) for the CLI's --json output and
// the evaluation reports.
#ifndef FUZZYGEO_CORE_UTIL_JSON_WRITER_H_
#define FUZZYGEO_CORE_UTIL_JSON_WRITER_H_

#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"

namespace fuzzygeo {

class JsonWriter {
 public:
  JsonWriter& BeginObject() { return Open('{'); }
  JsonWriter& EndObject() { return Close('}'); }
  JsonWriter& BeginArray() { return Open('['); }
  JsonWriter& EndArray() { return Close(']'); }
  JsonWriter& Key(const std::string& key) {
    Comma();
    Quote(key);
    out_ += ':';
    after_key_ = true;
    return *this;
  }
  JsonWriter& String(const std::string& s) {
    Comma();
    Quote(s);
    return *this;
  }
  JsonWriter& Int(int64_t v) {
    Comma();
    absl::StrAppend(&out_, v);
    return *this;
  }
  // JSON has no infinity or NaN: they are written as null.
  JsonWriter& Double(double v) {
    Comma();
    if (std::isfinite(v)) {
      absl::StrAppendFormat(&out_, "%.17g", v);
    } else {
      out_ += "null";
    }
    return *this;
  }
  JsonWriter& Bool(bool v) {
    Comma();
    out_ += v ? "true" : "false";
    return *this;
  }
  template <typename Range>
  JsonWriter& IntArray(const Range& r) {
    BeginArray();
    for (auto v : r) Int(v);
    return EndArray();
  }
  template <typename Range>
  JsonWriter& DoubleArray(const Range& r) {
    BeginArray();
    for (auto v : r) Double(v);
    return EndArray();
  }
  const std::string& str() const { return out_; }

 private:
  JsonWriter& Open(char c) {
    Comma();
    out_ += c;
    first_.push_back(true);
    return *this;
  }
  JsonWriter& Close(char c) {
    out_ += c;
    first_.pop_back();
    return *this;
  }
  void Comma() {
    if (after_key_) {
      after_key_ = false;
      return;
    }
    if (!first_.empty()) {
      if (!first_.back()) out_ += ',';
      first_.back() = false;
    }
  }
  void Quote(const std::string& s) {
    out_ += '"';
    for (unsigned char c : s) {
      switch (c) {
        case '"': out_ += "\\\""; break;
        case '\\': out_ += "\\\\"; break;
        case '\n': out_ += "\\n"; break;
        case '\t': out_ += "\\t"; break;
        case '\r': out_ += "\\r"; break;
        default:
          if (c < 0x20) {
            absl::StrAppendFormat(&out_, "\\u%04x", c);
          } else {
            out_ += static_cast<char>(c);
          }
      }
    }
    out_ += '"';
  }

  std::string out_;
  std::vector<bool> first_;
  bool after_key_ = false;
};

}  // namespace fuzzygeo

#endif  // FUZZYGEO_CORE_UTIL_JSON_WRITER_H_
