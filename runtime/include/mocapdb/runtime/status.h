#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <utility>

namespace mocapdb::runtime {

// What kind of failure a Status is. Only what a caller acts on differently gets a code of its
// own: a read that failed may work when retried, a check that failed will not.
enum class StatusCode : uint8_t {
  kOk,
  kError,  // bad input or data that failed a check; the message says which
  kIo,     // a read of the database's source failed (the source's message)
};

// Result of an operation that can fail on bad input. The runtime reports errors by value (no
// exceptions), so that it can sit behind a C ABI and in engines built with -fno-exceptions.
class [[nodiscard]] Status {
 public:
  Status() = default;
  static Status Ok() { return Status(); }
  static Status Error(std::string message) {
    return Status(StatusCode::kError, std::move(message));
  }
  static Status IoError(std::string message) { return Status(StatusCode::kIo, std::move(message)); }

  bool ok() const { return code_ == StatusCode::kOk; }
  explicit operator bool() const { return ok(); }
  StatusCode code() const { return code_; }
  const std::string& message() const { return message_; }

  // The same failure, its message preceded by where it happened ("file: clip 'walk': ..."), so
  // that context added on the way up keeps the code.
  Status Prefixed(std::string_view context) const {
    if (ok()) return *this;
    std::string message(context);
    message += ": ";
    message += message_;
    return Status(code_, std::move(message));
  }

 private:
  Status(StatusCode code, std::string message) : code_(code), message_(std::move(message)) {}
  StatusCode code_ = StatusCode::kOk;
  std::string message_;
};

}  // namespace mocapdb::runtime
