// Error types for bad user input and bad files. Internal invariants use assert;
// anything a user can cause (a corrupt file, a bad number) throws slgp::Error
// with a message that says what is wrong and what to do.
#pragma once

#include <stdexcept>
#include <string>

namespace slgp {

class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& message) : std::runtime_error(message) {}
};

}  // namespace slgp
