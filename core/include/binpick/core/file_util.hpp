// Writing files so that nothing is lost or left half-written: whole files through a temporary
// name and a rename, append-only logs one complete line per write(2), every write checked.
#pragma once

#include <filesystem>
#include <functional>
#include <ostream>
#include <string>
#include <string_view>

namespace binpick {

/// Calls write(stream) on a temporary file beside `path`, then renames it to `path`.
/// Throws InputError naming the path when the folder is not writable, std::runtime_error naming
/// it when a write fails (disk full, I/O error); the temporary file is removed either way.
void write_atomically(const std::filesystem::path& path, const std::function<void(std::ostream&)>& write);

/// Renames the temporary file `tmp`, written whole and checked, to `path`; when the rename fails
/// removes `tmp` and throws std::runtime_error naming `path`.
void rename_into_place(const std::filesystem::path& tmp, const std::filesystem::path& path);

/// Writes all of `bytes` to the open file `fd`, retrying interrupted and short writes. Returns
/// the empty string, or why it stopped (the system's reason, e.g. "No space left on device").
std::string write_all(int fd, std::string_view bytes);

/// Reads a whole text file. Throws InputError naming the file when it cannot be read.
std::string read_text_file(const std::filesystem::path& path);

/// An append-only log file (JSONL): each append() hands the whole line to one write(2) call (so a
/// kill leaves at most one torn last line, which readers drop) and checks that all of it was
/// written. A line counts as done only once append() has returned.
class LineAppender {
 public:
  /// Opens `path` for appending (created when missing; `truncate` empties it first). Throws
  /// InputError naming the path when it cannot be opened.
  explicit LineAppender(std::filesystem::path path, bool truncate = false);
  ~LineAppender();
  LineAppender(const LineAppender&) = delete;
  LineAppender& operator=(const LineAppender&) = delete;

  /// Writes `line` and a newline. Throws std::runtime_error naming the file (and the system's
  /// reason, e.g. "No space left on device") when the write fails or is short.
  void append(std::string_view line);
  /// Closes the file, reporting an error that only shows at close. Idempotent.
  void close();
  [[nodiscard]] const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
  int fd_ = -1;
};

}  // namespace binpick
