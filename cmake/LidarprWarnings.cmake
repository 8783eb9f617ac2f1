# One warnings policy for every lidarpr target. Dependencies are included as SYSTEM
# headers, so these flags only judge our own code.
function(lidarpr_set_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wshadow -Wnon-virtual-dtor
                                           -Wold-style-cast -Wcast-align -Woverloaded-virtual)
  if(LIDARPR_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
endfunction()
