# The one place that sets the project's warnings. Warnings are errors only where the code is
# developed and checked (TUMBLE_WERROR=ON: tools/test and CI), not in a user's build, where a
# newer compiler's new warning must not stop the build.
option(TUMBLE_WERROR "Treat warnings as errors (on in tools/test and CI)" OFF)

function(tumble_set_warnings target)
  target_compile_options(${target} PRIVATE
    -Wall -Wextra -Wconversion -Wsign-conversion -Wshadow -Wpedantic
    -Wnon-virtual-dtor -Wcast-align -Wunused -Woverloaded-virtual -Wdouble-promotion)
  if(TUMBLE_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
    # GCC 12 at -O3 reports std::set<std::vector<...>> comparisons inside libstdc++ as reading
    # past a buffer (-Wstringop-overread); a false positive in the library's code, not ours.
    if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_GREATER_EQUAL 12)
      target_compile_options(${target} PRIVATE -Wno-error=stringop-overread)
    endif()
  endif()
endfunction()

# Sanitizers for the protocol build (TUMBLE_SANITIZE=ON): ASan + UBSan, abort on any report.
function(tumble_apply_sanitizers target)
  if(TUMBLE_SANITIZE)
    target_compile_options(${target} PRIVATE -fsanitize=address,undefined
                           -fno-sanitize-recover=all -fno-omit-frame-pointer)
    target_link_options(${target} PRIVATE -fsanitize=address,undefined)
  endif()
endfunction()
