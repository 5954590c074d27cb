// Shared by the fuzz targets: the bytes as text, as a few files in a fresh temporary folder (for the readers that
// take paths), and a small reader of numbers from the front of the input.
#pragma once

#include <dirent.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <fstream>
#include <new>
#include <string>
#include <vector>

namespace fuzz
{
/// The message of the last input refused (the replay checks a regression input's against its expectation).
inline std::string& lastRejection()
{
  static std::string message;
  return message;
}

/// An input the reader refused as it should (an exception naming the problem); with SP_FUZZ_VERBOSE set, printed.
/// Running out of memory names no problem of the input: a finding, not a refusal.
inline void rejected(const std::exception& e)
{
  static const bool verbose = std::getenv("SP_FUZZ_VERBOSE") != nullptr;
  if (dynamic_cast<const std::bad_alloc*>(&e) != nullptr)
  {
    std::fprintf(stderr, "finding: the reader ran out of memory (%s)\n", e.what());
    std::abort();
  }
  lastRejection() = e.what();
  if (verbose) std::fprintf(stderr, "rejected: %s\n", e.what());
}

/// The input read from the front: numbers, then the rest as bytes. Past the end it gives zeros.
struct Reader
{
  const std::uint8_t* data;
  std::size_t size, pos = 0;
  Reader(const std::uint8_t* d, std::size_t n) : data(d), size(n) {}
  std::uint32_t u8() { return pos < size ? data[pos++] : 0u; }
  // Each read in its own statement: the operands of | are evaluated in no set order.
  std::uint32_t u16()
  {
    const std::uint32_t lo = u8();
    return lo | (u8() << 8);
  }
  std::uint32_t u32()
  {
    const std::uint32_t lo = u16();
    return lo | (u16() << 16);
  }
  std::string bytes(std::size_t n)
  {
    n = std::min(n, size - pos);
    std::string s(reinterpret_cast<const char*>(data + pos), n);
    pos += n;
    return s;
  }
  std::string rest() { return bytes(size - pos); }
};

/// A temporary folder, removed (with its files) when it goes.
class TempDir
{
public:
  TempDir()
  {
    const char* base = std::getenv("TMPDIR");
    std::string tmpl = std::string(base && *base ? base : "/tmp") + "/sp_fuzz_XXXXXX";
    std::vector<char> buf(tmpl.begin(), tmpl.end());
    buf.push_back('\0');
    if (::mkdtemp(buf.data()) != nullptr) path_ = buf.data();
  }
  ~TempDir()
  {
    if (path_.empty()) return;
    if (DIR* d = ::opendir(path_.c_str()))
    {
      while (dirent* e = ::readdir(d))
        if (std::strcmp(e->d_name, ".") != 0 && std::strcmp(e->d_name, "..") != 0)
          ::unlink((path_ + "/" + e->d_name).c_str());
      ::closedir(d);
    }
    ::rmdir(path_.c_str());
  }
  const std::string& path() const { return path_; }
  void write(const std::string& name, const std::string& bytes) const
  {
    std::ofstream(path_ + "/" + name, std::ios::binary) << bytes;
  }

private:
  std::string path_;
};

/// The input as up to 8 files: each [u8 name length][name][u32 size, little-endian][bytes]. Names other than
/// [A-Za-z0-9._-] (or starting with '.') are skipped, so nothing is written outside the folder.
inline void unpackFiles(const std::uint8_t* data, std::size_t size, const TempDir& dir)
{
  Reader r(data, size);
  for (int k = 0; k < 8 && r.pos < r.size; ++k)
  {
    const std::string name = r.bytes(r.u8());
    const std::string bytes = r.bytes(r.u32());
    bool ok = !name.empty() && name[0] != '.';
    for (const char c : name)
      ok = ok && ((c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '.' || c == '_' ||
                  c == '-');
    if (ok) dir.write(name, bytes);
  }
}

}  // namespace fuzz
