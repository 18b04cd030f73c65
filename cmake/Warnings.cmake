# The one place that sets the project's warnings (developers' guide, rule 8).
function(tumble_set_warnings target)
  target_compile_options(${target} PRIVATE
    -Wall -Wextra -Wconversion -Wsign-conversion -Wshadow -Wpedantic
    -Wnon-virtual-dtor -Wcast-align -Wunused -Woverloaded-virtual -Wdouble-promotion
    -Werror)
endfunction()

# Sanitizers for the protocol build (TUMBLE_SANITIZE=ON): ASan + UBSan, abort on any report.
function(tumble_apply_sanitizers target)
  if(TUMBLE_SANITIZE)
    target_compile_options(${target} PRIVATE -fsanitize=address,undefined
                           -fno-sanitize-recover=all -fno-omit-frame-pointer)
    target_link_options(${target} PRIVATE -fsanitize=address,undefined)
  endif()
endfunction()
