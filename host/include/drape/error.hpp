// Errors carry the process exit code the CLI ends with, so that a library user can
// tell bad input from an unstable run from a device failure.
#pragma once

#include <stdexcept>
#include <string>

#include "drape/export.h"

namespace drape {

enum class ExitCode : int {
  Ok = 0,
  Failure = 1,      // device error, out of memory, I/O, anything else
  BadInput = 2,     // bad usage, invalid scene, refused output folder
  Unstable = 3,     // non-finite state, runaway particle, adaptive step below min_dt
  Interrupted = 130,
};

class DRAPE_API Error : public std::runtime_error {
 public:
  Error(ExitCode code, const std::string& message) : std::runtime_error(message), code_(code) {}
  ExitCode code() const { return code_; }

 private:
  ExitCode code_;
};

// An invalid scene or argument. The message starts with the JSON path of the key:
// "time.dt: must be > 0, got -0.01".
class DRAPE_API SceneError : public Error {
 public:
  explicit SceneError(const std::string& message) : Error(ExitCode::BadInput, message) {}
};

class DRAPE_API UnstableError : public Error {
 public:
  explicit UnstableError(const std::string& message) : Error(ExitCode::Unstable, message) {}
};

}  // namespace drape
