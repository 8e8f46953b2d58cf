cmake_minimum_required(VERSION 3.18)
# The version is written once, here; include/midframe_version.h, the sonames and the
# pkg-config files are generated from it.
project(midframe VERSION 0.1.0 LANGUAGES C)

set(CMAKE_C_STANDARD 11)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_C_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo)
endif()

option(MF_WERROR "Treat warnings as errors" ON)
option(MF_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(MF_TESTS "Build the tests" ON)
option(MF_BENCH "Build the benchmarks" ON)
# assert() is the library's check of programmer errors: keep it on in the test
# build, even optimised (-UNDEBUG after the build type's -DNDEBUG). `make bench`
# builds its own tree with MF_ASSERTS=OFF: the figures of the shipped build.
option(MF_ASSERTS "Keep assert() on in optimised builds (the test build)" ON)
option(MF_FUZZ "Build the libFuzzer targets fuzz/fuzz_*.c (needs CC=clang; see scripts/fuzz.sh)" OFF)

set(MF_WARNINGS -Wall -Wextra -Wshadow -Wstrict-prototypes -Wmissing-prototypes)
if(MF_WERROR)
  list(APPEND MF_WARNINGS -Werror)
endif()
if(MF_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
if(MF_FUZZ)
  if(NOT CMAKE_C_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "MF_FUZZ=ON needs clang (configure with CC=clang)")
  endif()
  # Coverage feedback for libFuzzer in every object; the fuzzer's main is linked into fuzz_* only.
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer
                      -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
if(MF_ASSERTS)
  add_compile_options(-UNDEBUG)
endif()
# POSIX interfaces (mkstemp, fsync, opendir, isatty) under -std=c11.
add_compile_definitions(_POSIX_C_SOURCE=200809L _DEFAULT_SOURCE)

find_package(OpenMP REQUIRED COMPONENTS C)
find_library(JANSSON_LIBRARY jansson REQUIRED)
find_path(JANSSON_INCLUDE_DIR jansson.h REQUIRED)
find_path(STB_INCLUDE_DIR stb_image_write.h PATH_SUFFIXES stb)
find_path(GIF_INCLUDE_DIR gif_lib.h)
find_library(GIF_LIBRARY gif)

# ---- Libraries (branch api) ---------------------------------------------------------------
# The pipeline `midframe` (include/midframe.h) and the tools `midframe_tools` (synth, render:
# include/midframe_tools.h), each static and shared. The core is free of giflib and stb. One set
# of objects per library serves both: position-independent, hidden by default, so the shared
# libraries export exactly the MF_API functions of the public headers, while the CLI, tests,
# benches and fuzzers link the static libraries and so still reach the internal functions.
option(MF_SHARED "Build the shared libraries libmidframe.so and libmidframe_tools.so" ON)
if(MF_FUZZ)
  set(MF_SHARED OFF) # the fuzzers link the static library; no sanitizer runtime in a .so
endif()
# The version: project(VERSION) above is the one place it is written. The header's macros
# (midframe_version.h), the soname and the pkg-config files come from it. Before 1.0 every
# minor release may change the ABI, so the soname carries MAJOR.MINOR; from 1.0, MAJOR.
configure_file(${CMAKE_SOURCE_DIR}/include/midframe_version.h.in
               ${CMAKE_BINARY_DIR}/include/midframe_version.h @ONLY)
if(PROJECT_VERSION_MAJOR EQUAL 0)
  set(MF_SOVERSION 0.${PROJECT_VERSION_MINOR})
else()
  set(MF_SOVERSION ${PROJECT_VERSION_MAJOR})
endif()
include(CheckCCompilerFlag)
check_c_compiler_flag(-fno-semantic-interposition MF_HAVE_NO_INTERPOSITION)

file(GLOB MF_LIB_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/src/*/*.c)
file(GLOB MF_TOOLS_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/src/tools/*.c)
list(REMOVE_ITEM MF_LIB_SOURCES ${MF_TOOLS_SOURCES})

# mf_library_objects(NAME SOURCES...): the shared compile settings of a library's objects.
function(mf_library_objects name)
  add_library(${name} OBJECT ${ARGN})
  set_target_properties(${name} PROPERTIES POSITION_INDEPENDENT_CODE ON C_VISIBILITY_PRESET hidden)
  target_include_directories(${name} PUBLIC ${CMAKE_SOURCE_DIR}/include ${CMAKE_BINARY_DIR}/include
                             PRIVATE ${CMAKE_SOURCE_DIR}/src)
  target_compile_options(${name} PRIVATE ${MF_WARNINGS})
  if(MF_HAVE_NO_INTERPOSITION)
    # Calls between the library's own public functions stay direct (and inlinable) under -fPIC.
    target_compile_options(${name} PRIVATE -fno-semantic-interposition)
  endif()
  target_link_libraries(${name} PUBLIC OpenMP::OpenMP_C)
endfunction()

mf_library_objects(mf_core_objects ${MF_LIB_SOURCES})
target_include_directories(mf_core_objects PRIVATE ${JANSSON_INCLUDE_DIR})
mf_library_objects(mf_tools_objects ${MF_TOOLS_SOURCES})
if(STB_INCLUDE_DIR)
  target_include_directories(mf_tools_objects PRIVATE ${STB_INCLUDE_DIR})
endif()
if(GIF_LIBRARY)
  target_include_directories(mf_tools_objects PRIVATE ${GIF_INCLUDE_DIR})
endif()
set(MF_PUBLIC_INCLUDES ${CMAKE_SOURCE_DIR}/include ${CMAKE_BINARY_DIR}/include)

add_library(midframe STATIC $<TARGET_OBJECTS:mf_core_objects>)
target_include_directories(midframe PUBLIC ${MF_PUBLIC_INCLUDES})
target_link_libraries(midframe PUBLIC OpenMP::OpenMP_C ${JANSSON_LIBRARY} m)
add_library(midframe_tools STATIC $<TARGET_OBJECTS:mf_tools_objects>)
target_link_libraries(midframe_tools PUBLIC midframe)
if(GIF_LIBRARY)
  target_link_libraries(midframe_tools PUBLIC ${GIF_LIBRARY})
endif()

if(MF_SHARED)
  add_library(midframe_shared SHARED $<TARGET_OBJECTS:mf_core_objects>)
  set_target_properties(midframe_shared PROPERTIES OUTPUT_NAME midframe
                        VERSION ${PROJECT_VERSION} SOVERSION ${MF_SOVERSION})
  target_include_directories(midframe_shared PUBLIC ${MF_PUBLIC_INCLUDES})
  target_link_libraries(midframe_shared PRIVATE OpenMP::OpenMP_C ${JANSSON_LIBRARY} m)
  # The tools' own copy of the internal helpers they use (errors, files, vector maths) comes
  # from the static core, kept local to the .so (--exclude-libs); the public functions of the
  # core resolve to libmidframe.so, listed first.
  add_library(midframe_tools_shared SHARED $<TARGET_OBJECTS:mf_tools_objects>)
  set_target_properties(midframe_tools_shared PROPERTIES OUTPUT_NAME midframe_tools
                        VERSION ${PROJECT_VERSION} SOVERSION ${MF_SOVERSION})
  target_include_directories(midframe_tools_shared PUBLIC ${MF_PUBLIC_INCLUDES})
  target_link_libraries(midframe_tools_shared PUBLIC midframe_shared PRIVATE midframe)
  target_link_options(midframe_tools_shared PRIVATE -Wl,--exclude-libs,libmidframe.a)
  if(GIF_LIBRARY)
    target_link_libraries(midframe_tools_shared PRIVATE ${GIF_LIBRARY})
  endif()
endif()

# Installation (`make install PREFIX=... DESTDIR=...`): headers, the libraries (static and
# shared), the program and relocatable pkg-config files midframe.pc and midframe-tools.pc.
include(GNUInstallDirs)
file(RELATIVE_PATH MF_PC_TO_PREFIX /prefix/${CMAKE_INSTALL_LIBDIR}/pkgconfig /prefix)
string(REGEX REPLACE "/$" "" MF_PC_TO_PREFIX "${MF_PC_TO_PREFIX}")
foreach(pc midframe midframe-tools)
  configure_file(${CMAKE_SOURCE_DIR}/cmake/${pc}.pc.in ${CMAKE_BINARY_DIR}/${pc}.pc @ONLY)
  install(FILES ${CMAKE_BINARY_DIR}/${pc}.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)
endforeach()
install(FILES ${CMAKE_SOURCE_DIR}/include/midframe.h ${CMAKE_SOURCE_DIR}/include/midframe_tools.h
              ${CMAKE_SOURCE_DIR}/include/midframe_export.h ${CMAKE_BINARY_DIR}/include/midframe_version.h
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(TARGETS midframe midframe_tools ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
if(MF_SHARED)
  install(TARGETS midframe_shared midframe_tools_shared LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
endif()
# ---- end of the libraries block (branch api) -----------------------------------------------

file(GLOB MF_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/cli/*.c)
add_executable(midframe_cli ${MF_CLI_SOURCES})
set_target_properties(midframe_cli PROPERTIES OUTPUT_NAME midframe)
target_include_directories(midframe_cli PRIVATE ${CMAKE_SOURCE_DIR}/cli)
target_compile_options(midframe_cli PRIVATE ${MF_WARNINGS})
target_link_libraries(midframe_cli PRIVATE midframe_tools)
install(TARGETS midframe_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR}) # branch api

if(MF_TESTS)
  enable_testing()
  find_library(CMOCKA_LIBRARY cmocka REQUIRED)
  find_path(CMOCKA_INCLUDE_DIR cmocka.h REQUIRED)
  file(GLOB MF_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/tests/test_*.c)
  file(GLOB MF_TEST_SUPPORT CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/tests/support/*.c)
  add_library(mf_test_support STATIC ${MF_TEST_SUPPORT})
  target_include_directories(mf_test_support PUBLIC ${CMAKE_SOURCE_DIR}/tests/support ${CMAKE_SOURCE_DIR}/src ${CMOCKA_INCLUDE_DIR})
  target_compile_options(mf_test_support PRIVATE ${MF_WARNINGS})
  target_link_libraries(mf_test_support PUBLIC midframe ${CMOCKA_LIBRARY})
  target_compile_definitions(mf_test_support PUBLIC
    MF_SHARED_DATA_DIR="${CMAKE_SOURCE_DIR}/../shared/data"
    MF_TEST_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
  # Every test has a time limit (a hang fails within it instead of stalling CI):
  # MF_TEST_TIMEOUT seconds, 3x for the two slow ones (test_track and cli_run,
  # 25 s and 10 s on an idle 2-core box), 5x more under the sanitizers.
  # A test that cannot run (no ../shared/data) exits 77 and shows as "Skipped".
  set(MF_TEST_TIMEOUT 120 CACHE STRING "Seconds one test may take before CTest fails it")
  set(mf_timeout_scale 1)
  if(MF_SANITIZE)
    set(mf_timeout_scale 5)
  endif()
  function(mf_test_limits name)
    set(limit ${MF_TEST_TIMEOUT})
    if(name STREQUAL "test_track" OR name STREQUAL "cli_run")
      math(EXPR limit "${limit} * 3")
    endif()
    math(EXPR limit "${limit} * ${mf_timeout_scale}")
    set_tests_properties(${name} PROPERTIES TIMEOUT ${limit} SKIP_RETURN_CODE 77)
  endfunction()
  foreach(src ${MF_TEST_SOURCES})
    get_filename_component(name ${src} NAME_WE)
    add_executable(${name} ${src})
    target_compile_options(${name} PRIVATE ${MF_WARNINGS} -Wno-missing-prototypes)
    target_link_libraries(${name} PRIVATE mf_test_support)
    add_test(NAME ${name} COMMAND ${name})
    # Passive OpenMP waiting: tests run side by side on few cores, where
    # spinning idle workers starve the busy ones (up to 7x slower).
    set_tests_properties(${name} PROPERTIES ENVIRONMENT
                         "MF_TEST_TMP=${CMAKE_BINARY_DIR}/test-tmp;OMP_WAIT_POLICY=passive")
    mf_test_limits(${name})
  endforeach()
  # End-to-end command tests: tests/cli/*.sh, each run with the midframe binary as $1.
  file(GLOB MF_CLI_TESTS CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/tests/cli/*.sh)
  foreach(script ${MF_CLI_TESTS})
    get_filename_component(name ${script} NAME_WE)
    add_test(NAME cli_${name} COMMAND bash ${script} $<TARGET_FILE:midframe_cli> ${CMAKE_SOURCE_DIR})
    set_tests_properties(cli_${name} PROPERTIES ENVIRONMENT "OMP_WAIT_POLICY=passive")
    mf_test_limits(cli_${name})
  endforeach()
endif()

if(MF_BENCH)
  # The analytic test meshes (tests/support/shapes.c: plain C, no cmocka), for the benches too.
  add_library(mf_bench_shapes STATIC ${CMAKE_SOURCE_DIR}/tests/support/shapes.c)
  target_include_directories(mf_bench_shapes PUBLIC ${CMAKE_SOURCE_DIR}/tests/support)
  target_compile_options(mf_bench_shapes PRIVATE ${MF_WARNINGS})
  target_link_libraries(mf_bench_shapes PUBLIC midframe)
  file(GLOB MF_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/bench/bench_*.c)
  foreach(src ${MF_BENCH_SOURCES})
    get_filename_component(name ${src} NAME_WE)
    add_executable(${name} ${src})
    target_include_directories(${name} PRIVATE ${CMAKE_SOURCE_DIR}/src)
    target_compile_options(${name} PRIVATE ${MF_WARNINGS} -Wno-missing-prototypes)
    target_link_libraries(${name} PRIVATE midframe mf_bench_shapes)
  endforeach()
endif()

if(MF_FUZZ)
  file(GLOB MF_FUZZ_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/fuzz/fuzz_*.c)
  foreach(src ${MF_FUZZ_SOURCES})
    get_filename_component(name ${src} NAME_WE)
    add_executable(${name} ${src})
    target_include_directories(${name} PRIVATE ${CMAKE_SOURCE_DIR}/src)
    # -Werror here even when MF_WERROR is off for the library (clang warns where gcc does not).
    target_compile_options(${name} PRIVATE ${MF_WARNINGS} -Werror)
    target_link_options(${name} PRIVATE -fsanitize=fuzzer)
    target_link_libraries(${name} PRIVATE midframe)
  endforeach()
endif()

# ---- Tests and benches against the split libraries (branch api) ------------------------------
# They use the tools (synth, render) and the internal headers beside the sources.
if(MF_TESTS)
  target_link_libraries(mf_test_support PUBLIC midframe_tools)
  if(MF_SHARED)
    # The shared libraries export exactly the MF_API functions of the public headers.
    add_test(NAME api_exports COMMAND bash ${CMAKE_SOURCE_DIR}/tests/api/exports.sh
             ${CMAKE_BINARY_DIR} ${CMAKE_SOURCE_DIR})
    # make install into a temporary DESTDIR, then a program built with pkg-config against it.
    set(MF_INSTALL_TEST_FLAGS "")
    if(MF_SANITIZE)
      set(MF_INSTALL_TEST_FLAGS -fsanitize=address,undefined)
    endif()
    add_test(NAME api_install COMMAND bash ${CMAKE_SOURCE_DIR}/tests/api/install.sh
             ${CMAKE_BINARY_DIR} ${CMAKE_C_COMPILER} ${MF_INSTALL_TEST_FLAGS})
    mf_test_limits(api_exports)
    mf_test_limits(api_install)
  endif()
endif()
if(MF_BENCH)
  target_include_directories(mf_bench_shapes PUBLIC ${CMAKE_SOURCE_DIR}/src)
  target_link_libraries(mf_bench_shapes PUBLIC midframe_tools)
endif()
