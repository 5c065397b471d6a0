# Fuzz targets: one per format that hostile bytes reach (README.md in this
# folder). Each is a libFuzzer LLVMFuzzerTestOneInput in <name>_fuzzer.cc,
# with a dictionary (dict/<name>.dict) and a checked-in corpus
# (corpus/<name>/).
#
#   normal and sanitizer builds (gcc): rotsync_fuzz_<name> is the target
#     linked with replay_main.cc, and ctest replays its corpus (fuzz.<name>,
#     label "fuzz", in the default run; under ASan/UBSan in build-asan);
#   ROTSYNC_SANITIZE=fuzzer (clang, scripts/fuzz): rotsync_fuzz_<name> is a
#     libFuzzer binary.
#
# rotsync_fuzz_seeds writes the seeds, from real messages; fuzz.seeds makes
# a fresh set and fuzz.seeds.<name> runs each target on it, so that the
# seed generator keeps up with the code.
function(rotsync_fuzz_target name)
  cmake_parse_arguments(F "" "" "SOURCES;LIBS" ${ARGN})
  set(target rotsync_fuzz_${name})
  if(ROTSYNC_FUZZ)
    add_executable(${target} ${name}_fuzzer.cc ${F_SOURCES})
    target_link_options(${target} PRIVATE -fsanitize=fuzzer)
    # libFuzzer runs the corpus once with -runs=0.
    set(replay_args -runs=0)
  else()
    add_executable(${target} ${name}_fuzzer.cc replay_main.cc ${F_SOURCES})
    set(replay_args)
  endif()
  # replay_main.cc asks whether the target defines the weak
  # LLVMFuzzerInitialize; in one unit with the target that is known, and
  # GCC warns that the address is never null.
  set_source_files_properties(replay_main.cc PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)
  target_include_directories(${target} PRIVATE ${PROJECT_SOURCE_DIR})
  target_link_libraries(${target} PRIVATE ${F_LIBS})
  set_target_properties(${target} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  rotsync_warnings(${target})

  add_test(NAME fuzz.${name}
    COMMAND ${target} ${replay_args} ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name})
  add_test(NAME fuzz.seeds.${name}
    COMMAND ${target} ${replay_args} ${CMAKE_CURRENT_BINARY_DIR}/seeds/${name})
  set_tests_properties(fuzz.${name} fuzz.seeds.${name} PROPERTIES LABELS "fuzz" TIMEOUT 300)
  set_tests_properties(fuzz.seeds.${name} PROPERTIES FIXTURES_REQUIRED rotsync_fuzz_seeds)
endfunction()

rotsync_fuzz_target(token LIBS rotsync::auth rotsync::text)
rotsync_fuzz_target(request LIBS rotsync::codec rotsync::auth rotsync::text)
rotsync_fuzz_target(settings LIBS rotsyncd_config rotsync::text)
# The harness's reader is compiled in alone: rotsync_load would bring gRPC.
rotsync_fuzz_target(frame SOURCES ${PROJECT_SOURCE_DIR}/load/frame_wire.cc LIBS rotsync::proto)

add_executable(rotsync_fuzz_seeds seeds.cc)
target_include_directories(rotsync_fuzz_seeds PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(rotsync_fuzz_seeds PRIVATE
  rotsync::auth rotsync::codec rotsync::config rotsyncd_config)
set_target_properties(rotsync_fuzz_seeds PROPERTIES
  RUNTIME_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
rotsync_warnings(rotsync_fuzz_seeds)
add_test(NAME fuzz.seeds
  COMMAND ${CMAKE_COMMAND} -E chdir ${CMAKE_CURRENT_BINARY_DIR}
          sh -c "rm -rf seeds && ./rotsync_fuzz_seeds seeds")
set_tests_properties(fuzz.seeds PROPERTIES
  LABELS "fuzz" TIMEOUT 60 FIXTURES_SETUP rotsync_fuzz_seeds)
