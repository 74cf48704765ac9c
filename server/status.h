// The core's error type. The service turns it into a grpc::Status in one
// place (grpc_status.h); nothing below the service knows about gRPC.
#pragma once

#include <string>
#include <utility>
#include <vector>

namespace segfill::server {

enum class ErrorCode {
  kOk,
  kInvalidArgument,     // a bad scene or request; fields say where
  kNotFound,            // no such job
  kFailedPrecondition,  // e.g. the result of an unfinished job
  kUnauthenticated,     // no or unknown token
  kPermissionDenied,    // e.g. cancelling another user's job
  kResourceExhausted,   // a limit of the server
  kUnavailable,         // shutting down
  kInternal,            // database or file system trouble
};

struct FieldError {
  std::string field;   // e.g. "materials[1].youngs_modulus"
  std::string reason;  // e.g. "must be > 0"
};

class Status {
 public:
  Status() = default;
  Status(ErrorCode code, std::string message, std::vector<FieldError> fields = {})
      : code_(code), message_(std::move(message)), fields_(std::move(fields)) {}

  bool ok() const { return code_ == ErrorCode::kOk; }
  ErrorCode code() const { return code_; }
  const std::string& message() const { return message_; }
  const std::vector<FieldError>& fields() const { return fields_; }

 private:
  ErrorCode code_ = ErrorCode::kOk;
  std::string message_;
  std::vector<FieldError> fields_;
};

inline Status OkStatus() { return Status(); }
inline Status NotFound(std::string m) { return {ErrorCode::kNotFound, std::move(m)}; }
inline Status FailedPrecondition(std::string m) {
  return {ErrorCode::kFailedPrecondition, std::move(m)};
}
inline Status Internal(std::string m) { return {ErrorCode::kInternal, std::move(m)}; }
inline Status InvalidArgument(std::string m, std::vector<FieldError> fields = {}) {
  return {ErrorCode::kInvalidArgument, std::move(m), std::move(fields)};
}

}  // namespace segfill::server
