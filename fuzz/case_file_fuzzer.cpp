// libFuzzer target for the case-file reader and validator: the input bytes are a case file.
//
// A bad case must end in sluice::CaseFileError (the located, all-problems-at-once report that
// `sluice check` prints); anything else escaping read_case_string (another exception type, a
// crash, a sanitizer report, a hang) is a bug in the reader. Built by scripts/fuzz.sh with clang
// and -fsanitize=fuzzer,address,undefined (fuzz/CMakeLists.txt), not by the main GCC build.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "solver/io/case_file.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  try {
    const sluice::CaseParams c = sluice::read_case_string(text, "fuzz.toml");
    (void)c;
  } catch (const sluice::CaseFileError& e) {
    // Every diagnostic must say something; an empty report would leave the user guessing.
    if (e.diagnostics().empty()) __builtin_trap();
    for (const sluice::CaseDiagnostic& d : e.diagnostics())
      if (d.message.empty()) __builtin_trap();
  }
  return 0;
}
