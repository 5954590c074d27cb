// A small tmpfs of the test's own, in a private mount namespace of the test process, to make a map directory
// read-only or full for real: root (as in CI) ignores file modes, but not a read-only mount nor a full file system.
// As root it needs only unshare(CLONE_NEWNS); elsewhere a user namespace (Debian allows them to users). Where the
// kernel allows neither, ok() is false and reason() says why (the caller skips with it).
#pragma once

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <string>

#include <fcntl.h>
#include <sched.h>
#include <sys/mount.h>
#include <unistd.h>

namespace substation_perception
{
namespace test
{
class ScratchMount
{
public:
  explicit ScratchMount(std::size_t size_bytes)
  {
    if (!enterPrivateNamespace(&reason_)) return;
    char tmpl[] = "/tmp/scratch_mount_XXXXXX";
    if (::mkdtemp(tmpl) == nullptr)
    {
      reason_ = std::string("mkdtemp: ") + std::strerror(errno);
      return;
    }
    path_ = tmpl;
    const std::string options = "size=" + std::to_string(size_bytes);
    if (::mount("tmpfs", path_.c_str(), "tmpfs", 0, options.c_str()) != 0)
    {
      reason_ = std::string("cannot mount a tmpfs: ") + std::strerror(errno);
      ::rmdir(path_.c_str());
      path_.clear();
      return;
    }
    mounted_ = true;
  }
  ~ScratchMount()
  {
    if (mounted_) ::umount2(path_.c_str(), MNT_DETACH);
    if (!path_.empty()) ::rmdir(path_.c_str());
  }
  ScratchMount(const ScratchMount&) = delete;
  ScratchMount& operator=(const ScratchMount&) = delete;

  bool ok() const { return mounted_; }
  const std::string& reason() const { return reason_; }
  const std::string& path() const { return path_; }

  bool setReadOnly(bool read_only)
  {
    const unsigned long flags = MS_REMOUNT | (read_only ? MS_RDONLY : 0);
    return ::mount("tmpfs", path_.c_str(), "tmpfs", flags, nullptr) == 0;
  }

  /// Writes a filler file until the file system is full; returns the bytes it took.
  std::size_t fill()
  {
    const int fd = ::open(filler().c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (fd < 0) return 0;
    const std::string block(4096, 'x');
    std::size_t total = 0;
    for (;;)
    {
      const ssize_t n = ::write(fd, block.data(), block.size());
      if (n <= 0) break;
      total += static_cast<std::size_t>(n);
    }
    ::close(fd);
    return total;
  }
  void unfill() { ::unlink(filler().c_str()); }
  std::string filler() const { return path_ + "/filler"; }

private:
  static bool enterPrivateNamespace(std::string* reason)
  {
    static int state = 0;  // 0 not tried, 1 in one, -1 failed (once per process: the namespace is the process's)
    static std::string why;
    if (state == 0)
    {
      state = -1;
      if (::unshare(CLONE_NEWNS) == 0)
        state = 1;
      else if (enterUserNamespace(&why))
        state = 1;
      // Mounts made here must not propagate to the machine's namespace.
      if (state == 1 && ::mount("none", "/", nullptr, MS_REC | MS_PRIVATE, nullptr) != 0)
      {
        why = std::string("cannot make the mounts private: ") + std::strerror(errno);
        state = -1;
      }
    }
    *reason = why;
    return state == 1;
  }

  static bool enterUserNamespace(std::string* why)
  {
    const uid_t uid = ::getuid();
    const gid_t gid = ::getgid();
    if (::unshare(CLONE_NEWUSER | CLONE_NEWNS) != 0)
    {
      *why = std::string("neither a mount namespace (not root) nor a user namespace: ") + std::strerror(errno);
      return false;
    }
    std::ofstream("/proc/self/setgroups") << "deny";
    std::ofstream("/proc/self/uid_map") << "0 " << uid << " 1";
    std::ofstream("/proc/self/gid_map") << "0 " << gid << " 1";
    return true;
  }

  std::string path_, reason_;
  bool mounted_ = false;
};

}  // namespace test
}  // namespace substation_perception
