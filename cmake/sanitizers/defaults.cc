// The sanitizers' run-time options and suppressions, compiled into every
// program of a sanitizer build (cmake/RotsyncSanitizers.cmake), so that
// every way a test or a server starts gets them. Options given in the
// environment (ASAN_OPTIONS, ...) are applied after these and win.
//
// Suppressions are for third-party code only, each with the library and
// the reason. Nothing of rotsync's may be suppressed here: fix it.

// Called by the run-times before they are set up: not instrumented.
#define ROTSYNC_SANITIZER_HOOK \
  __attribute__((visibility("default"), used, no_sanitize("address", "undefined", "thread")))

extern "C" {

#if defined(ROTSYNC_SANITIZE_address) || defined(ROTSYNC_SANITIZE_fuzzer)
// halt_on_error: the first report ends the program (and fails its test);
// abort_on_error: by SIGABRT, which ctest and libFuzzer both catch.
// detect_leaks: LeakSanitizer at exit (suppressions below).
// strict_init_order, check_initialization_order: static initialisers that
// read another file's globals before they are made.
// detect_stack_use_after_return: pointers to a returned frame's locals
// (in the test build; the fuzzers go without, a third faster).
ROTSYNC_SANITIZER_HOOK const char* __asan_default_options() {
  return "halt_on_error=1:abort_on_error=1:detect_leaks=1:check_initialization_order=1:"
         "strict_init_order=1:print_summary=1"
#if defined(ROTSYNC_SANITIZE_address)
         ":detect_stack_use_after_return=1"
#endif
      ;
}

ROTSYNC_SANITIZER_HOOK const char* __ubsan_default_options() {
  return "halt_on_error=1:abort_on_error=1:print_stacktrace=1";
}

// libcares (c-ares, gRPC's DNS resolver): a 10-byte allocation it keeps
// for the process's life, reported at exit by the client tests.
ROTSYNC_SANITIZER_HOOK const char* __lsan_default_suppressions() {
  return "leak:libcares.so\n";
}
#endif

#if defined(ROTSYNC_SANITIZE_thread)
ROTSYNC_SANITIZER_HOOK const char* __tsan_default_options() {
  return "halt_on_error=1:abort_on_error=1:second_deadlock_stack=1";
}

ROTSYNC_SANITIZER_HOOK const char* __tsan_default_suppressions() {
  return "";
}
#endif

}  // extern "C"
