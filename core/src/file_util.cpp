#include "binpick/core/file_util.hpp"

#include "binpick/core/error.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace binpick {

void write_atomically(const std::filesystem::path& path, const std::function<void(std::ostream&)>& write) {
  const std::filesystem::path tmp = path.string() + ".tmp" + std::to_string(::getpid());
  {
    std::ofstream os(tmp, std::ios::binary | std::ios::trunc);
    require_input(static_cast<bool>(os), path.string() + ": cannot write (folder missing or not writable)");
    try {
      write(os);
    } catch (...) {
      os.close();
      std::filesystem::remove(tmp);
      throw;
    }
    // close() flushes; a full disk may only show here.
    os.close();
    if (!os) {
      std::filesystem::remove(tmp);
      throw std::runtime_error(path.string() + ": write failed (disk full or I/O error)");
    }
  }
  rename_into_place(tmp, path);
}

void rename_into_place(const std::filesystem::path& tmp, const std::filesystem::path& path) {
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::filesystem::remove(tmp);
    throw std::runtime_error(path.string() + ": cannot rename temporary file: " + ec.message());
  }
}

std::string read_text_file(const std::filesystem::path& path) {
  std::ifstream is(path, std::ios::binary);
  require_input(static_cast<bool>(is), path.string() + ": file not found or not readable");
  std::ostringstream ss;
  ss << is.rdbuf();
  return ss.str();
}

LineAppender::LineAppender(std::filesystem::path path, bool truncate) : path_(std::move(path)) {
  fd_ = ::open(path_.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC | (truncate ? O_TRUNC : 0), 0644);
  require_input(fd_ >= 0, path_.string() + ": cannot write (" + std::strerror(errno) + ")");
}

LineAppender::~LineAppender() {
  if (fd_ >= 0) ::close(fd_);
}

void LineAppender::append(std::string_view line) {
  if (fd_ < 0) throw std::logic_error(path_.string() + ": append after close");
  std::string buffer;
  buffer.reserve(line.size() + 1);
  buffer.append(line);
  buffer.push_back('\n');
  // A failed write is cut back to the line's start, so the file keeps only complete lines.
  const off_t start = ::lseek(fd_, 0, SEEK_END);
  const std::string reason = write_all(fd_, buffer);
  if (!reason.empty()) {
    if (start >= 0) (void)::ftruncate(fd_, start);
    throw std::runtime_error(path_.string() + ": write failed (" + reason + ")");
  }
}

std::string write_all(int fd, std::string_view bytes) {
  std::size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return n < 0 ? std::strerror(errno) : "nothing written";
    done += static_cast<std::size_t>(n);
  }
  return {};
}

void LineAppender::close() {
  if (fd_ < 0) return;
  const int fd = fd_;
  fd_ = -1;
  if (::close(fd) != 0) throw std::runtime_error(path_.string() + ": write failed at close (" + std::strerror(errno) + ")");
}

}  // namespace binpick
