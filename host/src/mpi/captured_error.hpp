#pragma once
// A rank's own failure kept as an exit code and a message instead of thrown on, so the
// ranks can agree on it collectively before any of them leaves (no rank waits for one
// that is gone).
#include <exception>
#include <string>

#include "drape/error.hpp"

namespace drape::mpi {

struct CapturedError {
  int code = 0;  // 0: none; else the ExitCode the error carries (Failure for others)
  std::string message;
};

template <typename F>
CapturedError capture_error(F&& body) {
  try {
    body();
  } catch (const Error& e) {
    return {static_cast<int>(e.code()), e.what()};
  } catch (const std::exception& e) {
    return {static_cast<int>(ExitCode::Failure), e.what()};
  }
  return {};
}

}  // namespace drape::mpi
