// Without libFuzzer: runs every file of the folders (or files) given through the target once. CI replays the seed
// corpora and every crash that became a regression input so (scripts/fuzz runs the real fuzzing).
#include <dirent.h>
#include <sys/stat.h>

#include <cstdint>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size);

namespace
{
int runFile(const std::string& path)
{
  std::ifstream in(path, std::ios::binary);
  const std::vector<char> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  LLVMFuzzerTestOneInput(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size());
  return 1;
}
}  // namespace

int main(int argc, char** argv)
{
  int n = 0;
  for (int i = 1; i < argc; ++i)
  {
    struct stat st;
    if (::stat(argv[i], &st) != 0)
    {
      std::fprintf(stderr, "%s: no such file or folder\n", argv[i]);
      return 2;
    }
    if (!S_ISDIR(st.st_mode))
    {
      n += runFile(argv[i]);
      continue;
    }
    DIR* d = ::opendir(argv[i]);
    while (dirent* e = d ? ::readdir(d) : nullptr)
      if (e->d_name[0] != '.') n += runFile(std::string(argv[i]) + "/" + e->d_name);
    if (d) ::closedir(d);
  }
  std::printf("%d inputs replayed, none crashed\n", n);
  return n > 0 ? 0 : 1;
}
