# rotsync_warnings(target): the project's warning set, applied to its own
# targets only (never to generated or third-party code).
function(rotsync_warnings target)
  target_compile_options(${target} PRIVATE
    -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion
    -Wnon-virtual-dtor -Wold-style-cast -Wcast-align -Woverloaded-virtual
    -Wnull-dereference -Wdouble-promotion -Wimplicit-fallthrough)
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
    # GCC 12 reports impossible overlaps in std::string concatenation at -O3
    # (GCC bug 105329); the warning has no true positives in this code base.
    target_compile_options(${target} PRIVATE -Wno-restrict)
  endif()
  if(ROTSYNC_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
endfunction()
