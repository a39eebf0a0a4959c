// A bounded-time mutation fuzzer for the LLVMFuzzerTestOneInput targets, so that they run in CI with the
// project's normal compiler. Seeds: the files named on the command line and any folder's files (the
// target's committed corpus, tests/fuzz/corpus/<target>/). Mutations: bit flips, byte sets, insertions,
// deletions, splices and interesting values. Built with clang and -DMERIDIAN_LIBFUZZER=ON, the same targets
// link libFuzzer.
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size);

int main(int argc, char** argv) {
  double seconds = 10.0;
  std::uint64_t seed = 1;
  std::vector<std::string> corpus;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a.rfind("--seconds=", 0) == 0) {
      seconds = std::atof(a.c_str() + 10);
    } else if (a.rfind("--seed=", 0) == 0) {
      seed = std::strtoull(a.c_str() + 7, nullptr, 10);
    } else {
      std::vector<std::filesystem::path> files;
      if (std::filesystem::is_directory(a)) {
        for (const auto& e : std::filesystem::directory_iterator(a)) files.push_back(e.path());
      } else {
        files.push_back(a);
      }
      for (const auto& f : files) {
        std::ifstream in(f, std::ios::binary);
        std::stringstream ss;
        ss << in.rdbuf();
        corpus.push_back(ss.str());
      }
    }
  }
  if (corpus.empty()) corpus.push_back("");
  std::mt19937_64 rng(seed);
  auto pick = [&](std::size_t n) { return n ? static_cast<std::size_t>(rng() % n) : 0; };
  const std::uint8_t interesting[] = {0,   1,   0x7f, 0x80, 0xff, '\n', ' ', ':',
                                      '{', '}', '"',  '-',  '.',  'e',  'n', 'a'};
  for (const auto& c : corpus)
    LLVMFuzzerTestOneInput(reinterpret_cast<const std::uint8_t*>(c.data()), c.size());
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  std::uint64_t runs = 0;
  while (std::chrono::steady_clock::now() < end) {
    std::string s = corpus[pick(corpus.size())];
    const int edits = 1 + static_cast<int>(pick(8));
    for (int e = 0; e < edits; ++e) {
      switch (pick(6)) {
        case 0:
          if (!s.empty()) s[pick(s.size())] ^= static_cast<char>(1u << pick(8));
          break;
        case 1:
          if (!s.empty()) s[pick(s.size())] = static_cast<char>(interesting[pick(sizeof interesting)]);
          break;
        case 2:
          s.insert(pick(s.size() + 1), 1, static_cast<char>(rng()));
          break;
        case 3:
          if (!s.empty()) s.erase(pick(s.size()), 1 + pick(16));
          break;
        case 4: {
          const std::string& o = corpus[pick(corpus.size())];
          if (!o.empty()) {
            const std::size_t at = pick(o.size());
            s.insert(pick(s.size() + 1), o.substr(at, 1 + pick(64)));
          }
          break;
        }
        default:
          if (s.size() > 1) s.resize(pick(s.size()));
          break;
      }
    }
    LLVMFuzzerTestOneInput(reinterpret_cast<const std::uint8_t*>(s.data()), s.size());
    ++runs;
    if (runs % 64 == 0 && corpus.size() < 4096) corpus.push_back(s);  // keep some mutants as new seeds
  }
  std::printf("fuzz: %llu runs in %.0f s, no crash\n", static_cast<unsigned long long>(runs), seconds);
  return 0;
}
