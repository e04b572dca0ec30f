# solver/: orchestration (memory, OpenMP, Eigen, HDF5, I/O). Every .cpp under solver/ except the
# executable's main is part of the library, so adding a component needs no edit here.
file(GLOB_RECURSE SLUICE_SOLVER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
list(FILTER SLUICE_SOLVER_SOURCES EXCLUDE REGEX ".*/main\\.cpp$")

# The commit the executable is built from (provenance.json), fixed at configure time; "unknown"
# outside a git checkout or without git. Configuring again after a commit or checkout (the git
# log of HEAD is a configure dependency) keeps it current.
set(SLUICE_GIT_COMMIT "unknown")
set(SLUICE_GIT_DESCRIBE "unknown")
find_package(Git QUIET)
if(GIT_FOUND)
  execute_process(COMMAND ${GIT_EXECUTABLE} rev-parse HEAD WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
                  OUTPUT_VARIABLE git_commit OUTPUT_STRIP_TRAILING_WHITESPACE RESULT_VARIABLE git_rc ERROR_QUIET)
  if(git_rc EQUAL 0 AND git_commit)
    set(SLUICE_GIT_COMMIT "${git_commit}")
    execute_process(COMMAND ${GIT_EXECUTABLE} describe --always --dirty --tags WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
                    OUTPUT_VARIABLE git_describe OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
    if(git_describe)
      set(SLUICE_GIT_DESCRIBE "${git_describe}")
    endif()
    execute_process(COMMAND ${GIT_EXECUTABLE} rev-parse --absolute-git-dir WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
                    OUTPUT_VARIABLE git_dir OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
    if(git_dir AND EXISTS "${git_dir}/logs/HEAD")
      set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS "${git_dir}/logs/HEAD")
    endif()
  endif()
endif()
configure_file(${CMAKE_CURRENT_SOURCE_DIR}/io/build_info.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/generated/build_info.cpp @ONLY)

add_library(sluice_solver STATIC ${SLUICE_SOLVER_SOURCES} ${CMAKE_CURRENT_BINARY_DIR}/generated/build_info.cpp)
target_include_directories(sluice_solver PUBLIC ${PROJECT_SOURCE_DIR} ${HDF5_INCLUDE_DIRS})
target_link_libraries(sluice_solver PUBLIC sluice_kernels OpenMP::OpenMP_CXX Eigen3::Eigen
                      tomlplusplus::tomlplusplus fmt::fmt ${HDF5_C_LIBRARIES})
target_link_libraries(sluice_solver PRIVATE sluice_cholmod)
target_compile_definitions(sluice_solver PUBLIC SLUICE_VERSION="${PROJECT_VERSION}")

if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/main.cpp)
  add_executable(sluice main.cpp)
  target_link_libraries(sluice PRIVATE sluice_solver)
  if(CLI11_FOUND)
    target_link_libraries(sluice PRIVATE CLI11::CLI11)
  endif()
endif()
