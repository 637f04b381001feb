# cmake -DIN=file -DOUT=header -DNAME=identifier [-DNAMESPACE=ns] -P embed_text.cmake
# Writes a C++ header that holds the text of IN, unchanged, as the raw string
# literal NAMESPACE::NAME (default namespace relief::stimuli::gl::internal).
if(NOT NAMESPACE)
  set(NAMESPACE "relief::stimuli::gl::internal")
endif()
file(READ "${IN}" text)
set(delimiter "relief_embedded")
string(FIND "${text}" ")${delimiter}\"" clash)
if(NOT clash EQUAL -1)
  message(FATAL_ERROR "${IN} contains the raw-string delimiter ${delimiter}")
endif()
file(RELATIVE_PATH source "${CMAKE_CURRENT_LIST_DIR}/../.." "${IN}")
set(content "// Generated at build time from ${source} by stimuli/gl/embed_text.cmake.
// Do not edit; edit the source file.
#ifndef RELIEF_GENERATED_${NAME}_
#define RELIEF_GENERATED_${NAME}_

namespace ${NAMESPACE} {

inline constexpr char ${NAME}[] = R\"${delimiter}(${text})${delimiter}\";

}  // namespace ${NAMESPACE}

#endif  // RELIEF_GENERATED_${NAME}_
")
# Rewrite only on change, so that dependants are not rebuilt needlessly.
if(EXISTS "${OUT}")
  file(READ "${OUT}" old)
  if(old STREQUAL content)
    return()
  endif()
endif()
file(WRITE "${OUT}" "${content}")
