// The bad-case corpus (tests/io/bad_cases/*.toml): each file is a case that sluice must refuse,
// with the exact messages it must print. Its first line says what it shows, the second
//   # exit: N          the exit status of `sluice check` (2 invalid case file, 3 particles cannot be placed)
// and its last lines (at the end, so that they do not move the lines the messages name)
//   # expect: LINE     each diagnostic, exactly, in order; the file is named by its bare file name
// The in-process test runs the reader and the scene build (seeding, fluid grid) as `sluice` does;
// the CLI test runs `sluice check` on every file and finds the same lines on stderr.
#include <doctest/doctest.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <sys/wait.h>
#include <vector>

#include "solver/io/case_file.hpp"
#include "solver/particles/seeding.hpp"
#include "solver/scene.hpp"
#include "tests/support/temp_dir.hpp"

namespace fs = std::filesystem;

namespace {

struct BadCase {
  fs::path path;
  std::string text;
  int exit = -1;
  std::vector<std::string> expect;
};

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

std::vector<BadCase> bad_cases() {
  std::vector<BadCase> out;
  for (const auto& e : fs::directory_iterator(fs::path(SLUICE_SOURCE_DIR) / "tests" / "io" / "bad_cases"))
    if (e.path().extension() == ".toml") {
      BadCase b;
      b.path = e.path();
      b.text = slurp(e.path());
      std::istringstream lines(b.text);
      for (std::string l; std::getline(lines, l);) {
        if (l.rfind("# exit: ", 0) == 0) b.exit = std::stoi(l.substr(8));
        if (l.rfind("# expect: ", 0) == 0) b.expect.push_back(l.substr(10));
      }
      out.push_back(std::move(b));
    }
  std::sort(out.begin(), out.end(), [](const BadCase& a, const BadCase& b) { return a.path < b.path; });
  return out;
}

/// What `sluice check` does before it prints the scene: exit status and messages, one per line.
std::pair<int, std::vector<std::string>> check(const std::string& text, const std::string& name) {
  try {
    const sluice::CaseParams p = sluice::read_case_string(text, name);
    (void)sluice::build_scene(p);
  } catch (const sluice::CaseFileError& e) {
    std::vector<std::string> lines;
    for (const auto& d : e.diagnostics()) lines.push_back(d.str());
    return {2, lines};
  } catch (const sluice::seeding::SeedingError& e) {
    return {3, {e.what()}};
  } catch (const std::invalid_argument& e) {
    return {2, {name + ": error: " + e.what()}};
  }
  return {0, {}};
}

}  // namespace

TEST_CASE("bad cases: each is refused with exactly its messages") {
  const std::vector<BadCase> cases = bad_cases();
  CHECK(cases.size() >= 30);
  for (const BadCase& b : cases) {
    const std::string name = b.path.filename().string();
    CAPTURE(name);
    REQUIRE_MESSAGE(b.exit > 0, "no '# exit: N' line");
    REQUIRE_MESSAGE(!b.expect.empty(), "no '# expect:' line");
    const auto [rc, lines] = check(b.text, name);
    CHECK(rc == b.exit);
    CHECK(lines == b.expect);
  }
}

TEST_CASE("bad cases: sluice check exits with the status and prints the messages") {
  REQUIRE(fs::exists(fs::path(SLUICE_EXECUTABLE)));
  sluice::testing::TempDir dir("bad_cases");
  for (const BadCase& b : bad_cases()) {
    const std::string name = b.path.filename().string();
    CAPTURE(name);
    // Run from a copy named as in the expectations, in the working directory of the command.
    fs::copy_file(b.path, dir.path() / name);
    const fs::path err = dir.path() / (name + ".err");
    std::string cmd = "cd '";
    cmd.append(dir.path().string()).append("' && '").append(SLUICE_EXECUTABLE).append("' check '").append(name);
    cmd.append("' >/dev/null 2>'").append(err.string()).append("'");
    const int status = std::system(cmd.c_str());
    CHECK((WIFEXITED(status) ? WEXITSTATUS(status) : -1) == b.exit);
    const std::string printed = slurp(err);
    for (const std::string& line : b.expect) CHECK_MESSAGE(printed.find(line) != std::string::npos, line);
  }
}
