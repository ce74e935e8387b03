#pragma once

#include <string>
#include <utility>

namespace mocapdb::runtime {

// Result of an operation that can fail on bad input. The runtime reports errors by value (no
// exceptions), so that it can sit behind a C ABI and in engines built with -fno-exceptions.
class [[nodiscard]] Status {
 public:
  Status() = default;
  static Status Ok() { return Status(); }
  static Status Error(std::string message) { return Status(std::move(message)); }

  bool ok() const { return !failed_; }
  explicit operator bool() const { return ok(); }
  const std::string& message() const { return message_; }

 private:
  explicit Status(std::string message) : failed_(true), message_(std::move(message)) {}
  bool failed_ = false;
  std::string message_;
};

}  // namespace mocapdb::runtime
