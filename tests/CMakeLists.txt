# One doctest executable per tree (kernels, solver, physics, fluid...), each test case registered
# with CTest one by one. Any .cpp in tests/<tree>/ joins that tree's executable (tests/support/ excepted).
find_package(doctest REQUIRED)
set(SLUICE_TEST_THREADS 1 CACHE STRING "OMP_NUM_THREADS of each CTest test")
include(${doctest_DIR}/doctest.cmake)

add_library(sluice_test_main STATIC main.cpp)
target_link_libraries(sluice_test_main PUBLIC doctest::doctest)

# tests/support/: helpers shared by the trees, not a tree itself; its .cpp files (the collision
# engine's serial oracle) form this library.
file(GLOB SLUICE_TEST_SUPPORT_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/support/*.cpp)
add_library(sluice_test_support STATIC ${SLUICE_TEST_SUPPORT_SOURCES})
target_link_libraries(sluice_test_support PUBLIC sluice_solver)

file(GLOB SLUICE_TEST_TREES LIST_DIRECTORIES true ${CMAKE_CURRENT_SOURCE_DIR}/*)
foreach(tree ${SLUICE_TEST_TREES})
  get_filename_component(name ${tree} NAME)
  if(IS_DIRECTORY ${tree} AND NOT name STREQUAL "support")
    file(GLOB_RECURSE srcs CONFIGURE_DEPENDS ${tree}/*.cpp)
    if(srcs)
      add_executable(test_${name} ${srcs})
      target_link_libraries(test_${name} PRIVATE sluice_test_main sluice_test_support)
      target_compile_definitions(test_${name} PRIVATE SLUICE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
      if(TARGET sluice)
        # Tests that drive the executable get its path and are built after it.
        add_dependencies(test_${name} sluice)
        target_compile_definitions(test_${name} PRIVATE SLUICE_EXECUTABLE="$<TARGET_FILE:sluice>")
      endif()
      # One OpenMP thread per test by default: CTest runs tests side by side, and on a small shared
      # machine oversubscribed spinning OpenMP teams slow a test by orders of magnitude. Tests that
      # check thread-count independence set their thread counts themselves (omp_set_num_threads).
      # The sanitizer presets set SLUICE_TEST_THREADS=2, so that every parallel region runs a team.
      # tests/trust counts allocations and names their call sites (dladdr needs exported symbols).
      if(name STREQUAL "trust")
        set_target_properties(test_${name} PROPERTIES ENABLE_EXPORTS ON)
      endif()
      doctest_discover_tests(test_${name} TEST_PREFIX "${name}: "
                             PROPERTIES LABELS "${name}" ENVIRONMENT "OMP_NUM_THREADS=${SLUICE_TEST_THREADS}")
    endif()
  endif()
endforeach()
