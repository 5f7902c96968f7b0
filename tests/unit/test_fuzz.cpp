// Seeded mutation fuzzing of every reader: mutated files must either read or throw um::Error
// (never crash, never throw anything else). The regression corpus in tests/data/fuzz_corpus
// holds inputs that once broke a reader; each must still be handled.
#include <fstream>

#include "core/errors.h"
#include "io/readers.h"
#include "test_support.h"

using namespace um;
namespace fs = std::filesystem;

namespace {

struct Rng {
  std::uint64_t s;
  std::uint64_t next() {
    s += 0x9e3779b97f4a7c15ull;
    std::uint64_t z = s;
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
  }
  std::size_t below(std::size_t n) { return n ? static_cast<std::size_t>(next() % n) : 0; }
};

std::string slurp(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(f), {});
}
void write(const fs::path& p, const std::string& text) {
  std::ofstream f(p, std::ios::binary);
  f << text;
}

std::string mutate(std::string s, Rng& rng) {
  static const char* tokens[] = {"<", ">", "\"", "&", "-", "e999", "nan", ",", "\x01", "]", "{", "}",
                                 "1e-320", "dim=\"5\"", "999999999999", " z", "M", "L", "\n"};
  const int edits = 1 + static_cast<int>(rng.below(4));
  for (int e = 0; e < edits && !s.empty(); ++e) {
    const std::size_t at = rng.below(s.size());
    switch (rng.below(5)) {
      case 0: s[at] = static_cast<char>(rng.below(256)); break;
      case 1: s.erase(at, 1 + rng.below(16)); break;
      case 2: s.insert(at, tokens[rng.below(sizeof tokens / sizeof *tokens)]); break;
      case 3: s.resize(at); break;
      default: {
        const std::size_t from = rng.below(s.size());
        s.insert(at, s.substr(from, 1 + rng.below(40)));
      }
    }
  }
  return s;
}

template <class ReadFn>
void fuzz(const std::string& seed_text, const fs::path& target, int iterations, std::uint64_t seed,
          ReadFn read) {
  Rng rng{seed};
  for (int i = 0; i < iterations; ++i) {
    const std::string m = mutate(seed_text, rng);
    write(target, m);
    try {
      read();
    } catch (const Error&) {
      // expected for most mutations
    } catch (const std::exception& e) {
      FAIL() << "iteration " << i << ": non-um exception " << typeid(e).name() << ": " << e.what()
             << "\ninput:\n" << m.substr(0, 2000);
    }
  }
}

}  // namespace

TEST(Fuzz, ReconstructSectionAndSeriesFiles) {
  const fs::path demo = test::shared_docs() / "format-examples/reconstruct";
  UM_REQUIRE_PATH(demo);
  const fs::path dir = test::temp_dir("rec");
  fs::copy(demo / "demo.ser", dir / "demo.ser");
  fs::copy(demo / "demo.1", dir / "demo.1");
  const std::string sec = slurp(demo / "demo.2");
  Progress p;
  fuzz(sec, dir / "demo.2", 400, 1, [&] { read_reconstruct(dir / "demo.ser", p); });
  write(dir / "demo.2", sec);
  fuzz(slurp(demo / "demo.ser"), dir / "demo.ser", 200, 2, [&] { read_reconstruct(dir / "demo.ser", p); });
}

TEST(Fuzz, Jser) {
  const fs::path f = test::shared_docs() / "format-examples/pyreconstruct-jser/demo.jser";
  UM_REQUIRE_PATH(f);
  const fs::path dir = test::temp_dir("jser");
  Progress p;
  fuzz(slurp(f), dir / "x.jser", 400, 3, [&] { read_jser(dir / "x.jser", p); });
}

TEST(Fuzz, Trakem2) {
  const fs::path f = test::shared_docs() / "format-examples/trakem2/demo_trakem2.xml";
  UM_REQUIRE_PATH(f);
  const fs::path dir = test::temp_dir("t2");
  Progress p;
  fuzz(slurp(f), dir / "x.xml", 400, 4, [&] { read_trakem2(dir / "x.xml", p); });
}

TEST(Fuzz, NrrdHeader) {
  const fs::path dir = test::temp_dir("nrrd");
  std::string text = "NRRD0004\ntype: uint8\ndimension: 3\nsizes: 4 3 2\nspacings: 0.5 0.5 1\nencoding: raw\n\n";
  for (int i = 0; i < 24; ++i) text.push_back(static_cast<char>(i % 3));
  Progress p;
  fuzz(text, dir / "x.nrrd", 400, 5, [&] { read_label_volume(dir / "x.nrrd", {}, p); });
}

TEST(Fuzz, RegressionCorpus) {
  const fs::path corpus = test::source_dir() / "tests/data/fuzz_corpus";
  UM_REQUIRE_PATH(corpus);
  Progress p;
  std::size_t n = 0;
  for (const auto& e : fs::recursive_directory_iterator(corpus)) {
    if (!e.is_regular_file()) continue;
    const fs::path path = e.path();
    const std::string ext = path.extension().string();
    if (ext != ".ser" && ext != ".jser" && ext != ".xml" && ext != ".nrrd" && ext != ".nhdr") continue;
    ++n;
    try {
      read_any(path, p);
    } catch (const Error&) {
    } catch (const std::exception& ex) {
      ADD_FAILURE() << path << ": non-um exception " << ex.what();
    }
  }
  EXPECT_GT(n, 0u);
}
