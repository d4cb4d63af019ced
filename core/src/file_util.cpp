#include "binpick/core/file_util.hpp"

#include "binpick/core/error.hpp"

#include <fstream>
#include <sstream>
#include <unistd.h>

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
    os.flush();
    if (!os) {
      os.close();
      std::filesystem::remove(tmp);
      throw InputError(path.string() + ": write failed (disk full?)");
    }
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::filesystem::remove(tmp);
    throw InputError(path.string() + ": cannot rename temporary file: " + ec.message());
  }
}

std::string read_text_file(const std::filesystem::path& path) {
  std::ifstream is(path, std::ios::binary);
  require_input(static_cast<bool>(is), path.string() + ": file not found or not readable");
  std::ostringstream ss;
  ss << is.rdbuf();
  return ss.str();
}

}  // namespace binpick
