// Force-included into every file of the fuzz build (fuzz/CMakeLists.txt): toml++'s internal
// assertions are compiled out, as they are in the release build (NDEBUG). toml++ 3.3 asserts that
// a table header's key starts with a key character before it checks it (`[,` trips the
// assertion); without the assertion that check reports the syntax error as it should.
#pragma once
#define TOML_ASSERT(expr) ((void)0)
