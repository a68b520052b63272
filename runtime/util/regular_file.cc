#include "util/regular_file.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace hydra {
namespace {

const char* KindOf(mode_t mode) {
  if (S_ISDIR(mode)) return "a directory";
  if (S_ISFIFO(mode)) return "a named pipe (FIFO)";
  if (S_ISSOCK(mode)) return "a socket";
  if (S_ISCHR(mode)) return "a character device";
  if (S_ISBLK(mode)) return "a block device";
  return "not a regular file";
}

}  // namespace

Status OpenRegularFile(const std::string& path, int* fd, uint64_t* size) {
  // O_NONBLOCK: opening a FIFO with no writer returns at once instead of
  // waiting for one; it changes nothing for a regular file.
  const int f = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_NOCTTY | O_CLOEXEC);
  if (f < 0)
    return Status(errno == ENOENT ? StatusCode::kNotFound : StatusCode::kIoError,
                  "cannot open " + path + ": " + std::strerror(errno));
  struct stat st {};
  if (fstat(f, &st) != 0) {
    const int err = errno;
    ::close(f);
    return Status(StatusCode::kIoError, "cannot stat " + path + ": " + std::strerror(err));
  }
  if (!S_ISREG(st.st_mode)) {
    ::close(f);
    return Status(StatusCode::kIoError,
                  path + " is " + KindOf(st.st_mode) + ", not a regular file");
  }
  *fd = f;
  *size = static_cast<uint64_t>(st.st_size);
  return Status::Ok();
}

Status ReadRegularFile(const std::string& path, uint64_t max_bytes, std::vector<uint8_t>* out) {
  int fd = -1;
  uint64_t size = 0;
  Status s = OpenRegularFile(path, &fd, &size);
  if (!s.ok()) return s;
  if (size > max_bytes) {
    ::close(fd);
    return Status(StatusCode::kInvalidArgument, path + " is " + std::to_string(size) +
                                                    " bytes, more than the " +
                                                    std::to_string(max_bytes) + " allowed");
  }
  out->resize(size);
  uint64_t got = 0;
  while (got < size) {
    const ssize_t n = ::read(fd, out->data() + got, size - got);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      const int err = n < 0 ? errno : 0;
      ::close(fd);
      return Status(StatusCode::kIoError,
                    "cannot read " + path + ": " + (n < 0 ? std::strerror(err) : "file shrank"));
    }
    got += static_cast<uint64_t>(n);
  }
  ::close(fd);
  return Status::Ok();
}

}  // namespace hydra
