cmake_minimum_required(VERSION 3.25)
project(avspeech VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo)
endif()

option(AVSPEECH_WERROR "Treat compiler warnings as errors" OFF)
option(AVSPEECH_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(AVSPEECH_BENCHMARKS "Build the benchmarks (bench/)" ON)
option(AVSPEECH_FUZZ "Build only the libFuzzer targets (fuzz/; needs clang): see fuzz/run-fuzzers.sh" OFF)

# Warnings apply to our code only; generated protobuf sources get their own target.
add_library(avspeech_warnings INTERFACE)
target_compile_options(avspeech_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow)
if(AVSPEECH_WERROR)
  target_compile_options(avspeech_warnings INTERFACE -Werror)
endif()

# A unity build compiles each target's sources a batch at a time, as one unit, so that the
# heavy headers (Boost.Asio and Beast, protobuf, nlohmann-json) are parsed once per batch
# instead of once per file: fresh builds (CI's, deploy/run-tests.sh's) take less time, while
# editing one file recompiles its whole batch (docs/ci.md has the figures).
option(AVSPEECH_UNITY_BUILD "Compile each target's sources in batches (faster fresh builds)" OFF)
if(AVSPEECH_UNITY_BUILD)
  set(CMAKE_UNITY_BUILD ON)
  set(CMAKE_UNITY_BUILD_BATCH_SIZE 8)
  # GCC takes a source included into a unity file for a header, and warns of a class that
  # holds a type of the anonymous namespace (or a coroutine's frame that does), which only
  # matters in a header that several units include.
  target_compile_options(avspeech_warnings INTERFACE $<$<CXX_COMPILER_ID:GNU>:-Wno-subobject-linkage>)
endif()

if(AVSPEECH_FUZZ)
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined)
endif()
if(AVSPEECH_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined)
endif()

# Data files ship next to the binaries in the build tree and under share/ when installed;
# programs look in AVSPEECH_DATA_DIR (overridable at run time with --data-dir / AVSPEECH_DATA).
set(AVSPEECH_SOURCE_DATA_DIR "${CMAKE_CURRENT_SOURCE_DIR}/data")
include(GNUInstallDirs)

# nlohmann-json (header-only, Debian's nlohmann-json3-dev) reads the JSON of the protocol
# and of the tunables' data files, natively and in the WebAssembly build alike.
# emscripten's sysroot has none: Debian's copy reaches the WebAssembly builds (this one's
# and tests/test_display_model_wasm.sh's) through a folder of its own, so that nothing else
# of /usr/include comes in.
find_path(AVSPEECH_NLOHMANN_DIR nlohmann/json.hpp PATHS /usr/include NO_DEFAULT_PATH NO_CMAKE_FIND_ROOT_PATH REQUIRED)
set(AVSPEECH_NLOHMANN_ONLY_DIR ${CMAKE_CURRENT_BINARY_DIR}/nlohmann-only)
file(MAKE_DIRECTORY ${AVSPEECH_NLOHMANN_ONLY_DIR})
file(CREATE_LINK ${AVSPEECH_NLOHMANN_DIR}/nlohmann ${AVSPEECH_NLOHMANN_ONLY_DIR}/nlohmann SYMBOLIC)
if(EMSCRIPTEN)
  add_library(nlohmann_json::nlohmann_json INTERFACE IMPORTED)
  target_include_directories(nlohmann_json::nlohmann_json INTERFACE ${AVSPEECH_NLOHMANN_ONLY_DIR})
else()
  find_package(nlohmann_json 3 REQUIRED)
endif()

# Compiles a data file into `target` as the text of a C++ raw string literal, in the header
# `include_name` of the target's own generated folder: for tunables whose one home is a data
# file and that a program needs without looking for data files when it runs (the clock
# estimator's, in every display; the prosody tracker's).
function(avspeech_embed_data target data_file include_name)
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${data_file})
  file(READ ${data_file} AVSPEECH_EMBEDDED_TEXT)
  configure_file(${PROJECT_SOURCE_DIR}/common/embedded_data.inc.in
                 ${CMAKE_CURRENT_BINARY_DIR}/generated/${include_name} @ONLY)
  target_include_directories(${target} PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
endfunction()

if(EMSCRIPTEN)
  # The browser display's WebAssembly face alone (client/web/ runs this build with emcmake):
  # the protobuf-free shared model, the client core and the face painter, nothing else.
  # The page's C interface reports errors it catches, so exceptions must work.
  add_compile_options(-fexceptions)
  add_link_options(-fexceptions)
  add_subdirectory(common)
  add_subdirectory(client/core)
  add_subdirectory(client/display)
  add_subdirectory(client/engine)
  add_subdirectory(client/web)
  return()
endif()

# LLVM's lld, where it is installed (deploy/install-deps.sh), links each of the ~60 programs
# (tests, benchmarks) in about half of GNU ld's time (docs/ci.md).
option(AVSPEECH_LLD "Link with lld when it is installed" ON)
if(AVSPEECH_LLD)
  include(CheckLinkerFlag)
  check_linker_flag(CXX -fuse-ld=lld AVSPEECH_HAVE_LLD)
  if(AVSPEECH_HAVE_LLD)
    add_link_options(-fuse-ld=lld)
  endif()
endif()

find_package(Threads REQUIRED)
find_package(Protobuf REQUIRED)
find_package(Boost 1.74 REQUIRED COMPONENTS program_options)
find_package(PkgConfig REQUIRED)
pkg_check_modules(ESPEAK_NG REQUIRED IMPORTED_TARGET espeak-ng)
pkg_check_modules(PORTAUDIO REQUIRED IMPORTED_TARGET portaudio-2.0)
# aubio: the pitch of the server's own audio, for the timeline's prosody track (prosody_tracker.hpp),
# linked from its static archive. Debian's libaubio.so needs 139 libraries (FFmpeg's codecs,
# librsvg, JACK, ...) for the file I/O this project does not use: loading them cost every process
# that speaks 26 MB of memory and the time to relocate them. The archive brings only the objects
# used (the pitch detectors, the FFT, the vectors), over FFTW.
find_library(AUBIO_ARCHIVE NAMES libaubio.a REQUIRED)
pkg_check_modules(FFTW3F REQUIRED IMPORTED_TARGET fftw3f)
add_library(aubio_static STATIC IMPORTED)
set_target_properties(aubio_static PROPERTIES IMPORTED_LOCATION "${AUBIO_ARCHIVE}" INTERFACE_LINK_LIBRARIES "PkgConfig::FFTW3F;m")
# alsa-lib: to check its configuration before PortAudio starts (common/speech_engine/audio/alsa_configuration.hpp).
pkg_check_modules(ALSA REQUIRED IMPORTED_TARGET alsa)

add_subdirectory(proto)
add_subdirectory(common)
add_subdirectory(server)
if(AVSPEECH_FUZZ)
  add_subdirectory(fuzz)  # the fuzz targets alone: no clients, tests, benchmarks or packages
  return()
endif()
add_subdirectory(client)
add_subdirectory(data)

include(CTest)
if(BUILD_TESTING)
  add_subdirectory(tests)
endif()
if(AVSPEECH_BENCHMARKS)
  add_subdirectory(bench)
elseif(BUILD_TESTING)
  add_subdirectory(bench/acoustic)  # the tests use its detector
endif()

# Installing: `cmake --install` and the .deb packages (cpack, deploy/debian/) use the same
# rules. Components: data (viseme mapping, faces, proto files, docs), server, display, cli.
install(TARGETS avspeech-display RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT display)
install(DIRECTORY proto/avspeech DESTINATION ${CMAKE_INSTALL_DATADIR}/avspeech/proto COMPONENT data
        FILES_MATCHING PATTERN "*.proto")
install(FILES README.md docs/architecture.md docs/protocol.md docs/kiosk.md docs/fleet.md docs/speech-dispatcher.md
        DESTINATION ${CMAKE_INSTALL_DATADIR}/doc/avspeech-data COMPONENT data)
# Configuration and units: a /usr install (the packages) puts them where Debian does,
# /etc/avspeech and /lib/systemd, any other prefix (/usr/local, /opt/avspeech) below itself.
# Decided at install time, because cpack installs into a staging directory ending in /usr
# and `cmake --install --prefix` may differ from the configured prefix.
install(CODE [[
  if(CMAKE_INSTALL_PREFIX MATCHES "(^|/)usr/?$")
    set(avspeech_sysconf_dir ../etc)
    set(avspeech_systemd_dir ../lib/systemd)
    set(avspeech_bin_path /usr/bin)
    set(avspeech_config_path /etc/avspeech)
  else()
    set(avspeech_sysconf_dir etc)
    set(avspeech_systemd_dir lib/systemd)
    set(avspeech_bin_path "${CMAKE_INSTALL_PREFIX}/bin")
    set(avspeech_config_path "${CMAKE_INSTALL_PREFIX}/etc/avspeech")
  endif()]] ALL_COMPONENTS)
install(FILES deploy/avspeechd.conf DESTINATION \${avspeech_sysconf_dir}/avspeech COMPONENT server)
# The broker side of a fleet's trust (docs/fleet.md): examples for the broker's own
# configuration, which the kiosk's package must not install into /etc/mosquitto itself.
install(FILES deploy/mosquitto/avspeech-fleet.conf deploy/mosquitto/avspeech-fleet.acl
        DESTINATION ${CMAKE_INSTALL_DATADIR}/doc/avspeech-server/examples/mosquitto COMPONENT server)
install(FILES deploy/avspeech-display.conf DESTINATION \${avspeech_sysconf_dir}/avspeech COMPONENT display)
# speech-dispatcher reads a module's configuration from its modules/ directory, by the
# module's name (sd_avspeech: avspeech.conf).
install(FILES deploy/speechd/avspeech.conf DESTINATION \${avspeech_sysconf_dir}/speech-dispatcher/modules
        COMPONENT speechd)
add_subdirectory(deploy/systemd)
include(deploy/debian/packages.cmake)
