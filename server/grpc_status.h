// The one place where the core's errors become gRPC statuses.
#pragma once

#include <grpcpp/support/status.h>

#include "server/status.h"

namespace segfill::server {

// INVALID_ARGUMENT lists every "field: reason" in the message, one per line,
// and carries them as segfill.v1.FieldViolations in the error details.
grpc::Status ToGrpcStatus(const Status& status);

}  // namespace segfill::server
