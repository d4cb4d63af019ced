// Error policy shared by every module (DESIGN.md §3).
// InputError = bad input (file, key, value): the CLI prints it on one line and exits 2.
#pragma once

#include <stdexcept>
#include <string>

namespace binpick {

/// Bad input: a file, key or value that is not what is expected. The message names the file,
/// the key or line, and what was expected. The CLI maps it to exit code 2.
class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Throws InputError(message) unless `condition` holds.
inline void require_input(bool condition, const std::string& message) {
  if (!condition) throw InputError(message);
}

}  // namespace binpick
