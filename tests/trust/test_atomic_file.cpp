// Atomic file replacement (solver/io/atomic_file.hpp, the HDF5 frame of hdf5_writer.hpp): the new
// content replaces the old under the final name, no temporary is left behind, and a write that
// fails leaves the previous file untouched and names the file.
#include <doctest/doctest.h>

#include <filesystem>
#include <string>
#include <vector>

#include "solver/io/atomic_file.hpp"
#include "solver/io/hdf5_snapshot.hpp"
#include "solver/io/hdf5_writer.hpp"
#include "tests/support/hdf5_compare.hpp"
#include "tests/support/temp_dir.hpp"
#include "tests/trust/run_support.hpp"

namespace fs = std::filesystem;
using namespace sluice;
using namespace sluice::testing;

TEST_CASE("atomic files: text and HDF5 files are replaced whole, without a temporary left") {
  TempDir dir("atomic");
  const fs::path f = dir.path() / "summary.json";
  CHECK(temporary_of(f) == dir.path() / "summary.json.tmp");
  write_file_atomically(f, "{\"a\": 1}\n");
  write_file_atomically(f, "{\"b\": 2}\n");
  CHECK(slurp(f) == "{\"b\": 2}\n");
  write_text(temporary_of(f), "stale leftover of a killed run");
  write_file_atomically(f, "{\"c\": 3}\n");
  CHECK(slurp(f) == "{\"c\": 3}\n");
  CHECK(!fs::exists(temporary_of(f)));

  const fs::path h = dir.path() / "records.h5";
  const double one = 1.0, two = 2.0;
  h5::write_file(h, [&](hid_t file) { h5::scalar_attribute(file, "value", H5T_NATIVE_DOUBLE, one); });
  h5::write_file(h, [&](hid_t file) { h5::scalar_attribute(file, "value", H5T_NATIVE_DOUBLE, two); });
  bool ok = false;
  const H5Contents c = h5_contents(h, ok);
  REQUIRE(ok);
  REQUIRE(c.count("/@value") == 1);
  CHECK(c.at("/@value").substr(c.at("/@value").find('|') + 1) == std::string(reinterpret_cast<const char*>(&two), 8));
  CHECK(!fs::exists(temporary_of(h)));

  // A write that throws half-way: the previous file stays, the temporary is removed.
  try {
    h5::write_file(h, [&](hid_t file) {
      h5::scalar_attribute(file, "value", H5T_NATIVE_DOUBLE, one);
      throw OutputError("HDF5: cannot write on purpose");
    });
    FAIL("no OutputError");
  } catch (const OutputError& e) {
    CHECK(std::string(e.what()).find(h.string() + ": HDF5: cannot write on purpose") == 0);
  }
  CHECK(first_difference(h5_contents(h, ok), c) == "");
  CHECK(!fs::exists(temporary_of(h)));

  // A folder that does not exist: an OutputError naming the file.
  const fs::path missing = dir.path() / "missing" / "summary.json";
  try {
    write_file_atomically(missing, "x");
    FAIL("no OutputError");
  } catch (const OutputError& e) {
    CHECK(std::string(e.what()).find(missing.string()) != std::string::npos);
  }
}
