# Writes version_info.cpp; configure_file leaves the file untouched when nothing changed,
# so an unchanged commit does not trigger a relink.
find_package(Git QUIET)
set(GIT_HASH "unknown")
if(GIT_FOUND)
  execute_process(COMMAND ${GIT_EXECUTABLE} describe --always --dirty --abbrev=10
                  WORKING_DIRECTORY ${SOURCE_DIR}
                  OUTPUT_VARIABLE GIT_HASH_OUT
                  RESULT_VARIABLE GIT_RESULT
                  ERROR_QUIET OUTPUT_STRIP_TRAILING_WHITESPACE)
  if(GIT_RESULT EQUAL 0 AND GIT_HASH_OUT)
    set(GIT_HASH "${GIT_HASH_OUT}")
  endif()
endif()
if(TORCH_CUDA)
  set(TORCH_CUDA 1)
else()
  set(TORCH_CUDA 0)
endif()
configure_file(${SOURCE_DIR}/src/core/version_info.cpp.in ${OUTPUT} @ONLY)
