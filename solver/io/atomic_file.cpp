// Crash-safe file replacement: see atomic_file.hpp (POSIX open/fsync/rename).
#include "solver/io/atomic_file.hpp"

#include <cerrno>
#include <cstring>
#include <system_error>

#include <fcntl.h>
#include <unistd.h>

#include "solver/io/hdf5_snapshot.hpp"

namespace sluice {

namespace {

/// fsync of the file or folder at `path` (opened read-only: enough for fsync on Linux).
void sync_path(const std::filesystem::path& path, bool folder) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC | (folder ? O_DIRECTORY : 0));
  if (fd < 0) throw OutputError("cannot open " + path.string() + " to flush it: " + std::strerror(errno));
  const int rc = ::fsync(fd);
  const int err = errno;
  ::close(fd);
  // A folder on a file system without folder fsync (EINVAL) is flushed with its files.
  if (rc != 0 && !(folder && err == EINVAL))
    throw OutputError("cannot flush " + path.string() + " to the disk: " + std::strerror(err));
}

}  // namespace

std::filesystem::path temporary_of(const std::filesystem::path& file) {
  std::filesystem::path tmp = file;
  tmp += ".tmp";
  return tmp;
}

void commit_file(const std::filesystem::path& tmp, const std::filesystem::path& file) {
  sync_path(tmp, false);
  std::error_code ec;
  std::filesystem::rename(tmp, file, ec);
  if (ec) throw OutputError("cannot rename " + tmp.string() + " to " + file.string() + ": " + ec.message());
}

void sync_folder(const std::filesystem::path& dir) { sync_path(dir.empty() ? std::filesystem::path(".") : dir, true); }

void write_file_atomically(const std::filesystem::path& file, const std::string& text) {
  const std::filesystem::path tmp = temporary_of(file);
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) throw OutputError("cannot write " + tmp.string() + ": " + std::strerror(errno));
  std::size_t done = 0;
  while (done < text.size()) {
    const ssize_t n = ::write(fd, text.data() + done, text.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      const int err = errno;
      ::close(fd);
      throw OutputError("cannot write " + tmp.string() + ": " + std::strerror(err));
    }
    done += static_cast<std::size_t>(n);
  }
  if (::close(fd) != 0) throw OutputError("cannot write " + tmp.string() + ": " + std::strerror(errno));
  commit_file(tmp, file);
}

}  // namespace sluice
