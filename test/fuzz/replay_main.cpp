// Without libFuzzer: runs every file of the folders (or files) given through the target once. CI replays the seed
// corpora and every crash that became a regression input so (scripts/fuzz runs the real fuzzing). Not crashing is
// not enough for a regression input (a 2 GB allocation or a 14-s spin does not crash): `--expect FILE` names, for
// each `regression-*` input of each target, what its refusal must say (test/fuzz/regressions.tsv), and one without
// an expectation fails.
#include "fuzz_input.h"

#include <dirent.h>
#include <sys/stat.h>

#include <cstdint>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <map>
#include <string>
#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size);

namespace
{
const char* const kAccepted = "(accepted)";  // the expectation of an input that must be read without a refusal

std::string baseName(const std::string& path)
{
  const std::size_t slash = path.rfind('/');
  return slash == std::string::npos ? path : path.substr(slash + 1);
}

/// Lines `target<TAB>input<TAB>what the refusal says` ('#' starts a comment): this target's, by input name.
bool readExpectations(const std::string& file, const std::string& target, std::map<std::string, std::string>* out)
{
  std::ifstream in(file);
  if (!in) return false;
  std::string line;
  while (std::getline(in, line))
  {
    if (line.empty() || line[0] == '#') continue;
    const std::size_t a = line.find('\t'), b = a == std::string::npos ? a : line.find('\t', a + 1);
    if (b == std::string::npos) continue;
    if (line.compare(0, a, target) == 0 && a == target.size())
      (*out)[line.substr(a + 1, b - a - 1)] = line.substr(b + 1);
  }
  return true;
}

struct Replay
{
  std::map<std::string, std::string> expected;
  int inputs = 0, passed = 0, failed = 0;

  void runFile(const std::string& path)
  {
    std::ifstream in(path, std::ios::binary);
    const std::vector<char> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    fuzz::lastRejection().clear();
    LLVMFuzzerTestOneInput(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size());
    ++inputs;
    const std::string name = baseName(path);
    if (name.compare(0, 11, "regression-") != 0) return;
    const auto e = expected.find(name);
    const std::string& got = fuzz::lastRejection();
    if (e == expected.end())
    {
      std::fprintf(stderr,
                   "FAILED %s: a regression input without an expectation (test/fuzz/regressions.tsv); "
                   "it was %s%s\n",
                   path.c_str(), got.empty() ? "accepted" : "refused: ", got.c_str());
      ++failed;
      return;
    }
    const bool ok = e->second == kAccepted ? got.empty() : !got.empty() && got.find(e->second) != std::string::npos;
    if (ok)
    {
      ++passed;
      return;
    }
    std::fprintf(stderr, "FAILED %s: expected %s'%s', got %s'%s'\n", path.c_str(),
                 e->second == kAccepted ? "" : "a refusal saying ", e->second.c_str(), got.empty() ? "no refusal" : "",
                 got.c_str());
    ++failed;
  }
};
}  // namespace

int main(int argc, char** argv)
{
  Replay replay;
  int first = 1;
  if (argc > 2 && std::string(argv[1]) == "--expect")
  {
    if (!readExpectations(argv[2], baseName(argv[0]), &replay.expected))
    {
      std::fprintf(stderr, "%s: cannot be read\n", argv[2]);
      return 2;
    }
    first = 3;
  }
  for (int i = first; i < argc; ++i)
  {
    struct stat st;
    if (::stat(argv[i], &st) != 0)
    {
      std::fprintf(stderr, "%s: no such file or folder\n", argv[i]);
      return 2;
    }
    if (!S_ISDIR(st.st_mode))
    {
      replay.runFile(argv[i]);
      continue;
    }
    DIR* d = ::opendir(argv[i]);
    while (dirent* e = d ? ::readdir(d) : nullptr)
      if (e->d_name[0] != '.') replay.runFile(std::string(argv[i]) + "/" + e->d_name);
    if (d) ::closedir(d);
  }
  std::printf("%d inputs replayed, none crashed; regression inputs: %d as expected, %d not\n", replay.inputs,
              replay.passed, replay.failed);
  return replay.inputs > 0 && replay.failed == 0 ? 0 : 1;
}
