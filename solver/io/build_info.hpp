// What built this executable, fixed when the build was configured (CMake, build_info.cpp.in):
// the git commit and `git describe` of the source tree ("unknown" outside a git checkout), the
// compiler and the build type. Recorded in provenance.json (docs/output.md).
#pragma once

namespace sluice::build_info {

extern const char* const git_commit;     ///< full hash of HEAD, or "unknown"
extern const char* const git_describe;   ///< git describe --always --dirty --tags, or "unknown"
extern const char* const compiler;       ///< compiler id and version
extern const char* const build_type;     ///< CMAKE_BUILD_TYPE

}  // namespace sluice::build_info
