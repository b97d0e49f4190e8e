#include "smc/dxl/bus_link.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <stdexcept>

namespace smc::dxl {
namespace {

flock whole_file(short type) {
  flock f{};
  f.l_type = type;
  f.l_whence = SEEK_SET;
  f.l_start = 0;
  f.l_len = 0;
  return f;
}

}  // namespace

LinkCheck check_bus_link(const std::string& link) {
  namespace fs = std::filesystem;
  LinkCheck c;
  std::error_code ec;
  const fs::file_status st = fs::symlink_status(link, ec);
  if (!fs::exists(st)) return c;
  if (!fs::is_symlink(st)) {
    c.state = LinkState::kNotALink;
    return c;
  }
  c.target = fs::read_symlink(link, ec).string();
  if (ec || c.target.rfind("/dev/pts/", 0) != 0) {
    c.state = LinkState::kNotALink;
    return c;
  }
  const int fd = ::open(c.target.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) {
    // Gone (ENOENT), or a pseudo-terminal whose device side has closed (EIO): stale. Anything
    // else (EBUSY, EACCES): someone's, left alone.
    c.state = errno == ENOENT || errno == EIO ? LinkState::kStale : LinkState::kLive;
    return c;
  }
  flock probe = whole_file(F_WRLCK);
  const bool marked = ::fcntl(fd, F_OFD_GETLK, &probe) == 0 && probe.l_type != F_UNLCK;
  ::close(fd);
  c.state = marked ? LinkState::kLive : LinkState::kStale;
  return c;
}

BusLinkMark::BusLinkMark(const std::string& slave_path) {
  fd_ = ::open(slave_path.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
  if (fd_ < 0) {
    throw std::runtime_error(slave_path +
                             ": cannot open the pseudo-terminal: " + std::strerror(errno));
  }
  flock mark = whole_file(F_WRLCK);
  if (::fcntl(fd_, F_OFD_SETLK, &mark) != 0) {
    const int e = errno;
    ::close(fd_);
    throw std::runtime_error(
        slave_path + ": cannot mark the pseudo-terminal (F_OFD_SETLK): " + std::strerror(e));
  }
}

BusLinkMark::~BusLinkMark() {
  if (fd_ >= 0) ::close(fd_);
}

}  // namespace smc::dxl
