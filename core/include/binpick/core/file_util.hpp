// Writing files atomically: to a temporary name beside the target, then rename, so a crash or
// an error never leaves a half-written output.
#pragma once

#include <filesystem>
#include <functional>
#include <ostream>
#include <string>

namespace binpick {

/// Calls write(stream) on a temporary file beside `path`, then renames it to `path`.
/// Throws InputError naming the path when the folder is not writable.
void write_atomically(const std::filesystem::path& path, const std::function<void(std::ostream&)>& write);

/// Reads a whole text file. Throws InputError naming the file when it cannot be read.
std::string read_text_file(const std::filesystem::path& path);

}  // namespace binpick
