# A program outside Relief that uses the installed package, as another
# project would (tests/install/CMakeLists.txt builds it against a
# temporary install prefix).
#
#   RELIEF_CONSUMER_COMPONENTS  the components to ask for (default
#                               "analysis;stimuli")
cmake_minimum_required(VERSION 3.25)
project(relief_consumer LANGUAGES CXX)

set(RELIEF_CONSUMER_COMPONENTS "analysis;stimuli" CACHE STRING "")
find_package(Relief 0.1 REQUIRED COMPONENTS ${RELIEF_CONSUMER_COMPONENTS})

# What the asked-for components brought, and nothing more: analysis alone
# brings base, and no GL, window system or image library.
foreach(c IN ITEMS base stimuli stimuli_gl protocols analysis)
  if(TARGET Relief::${c})
    list(APPEND loaded ${c})
  endif()
endforeach()
message(STATUS "Relief ${Relief_VERSION} components loaded: ${loaded}")
if(RELIEF_CONSUMER_COMPONENTS STREQUAL "analysis")
  if(NOT loaded STREQUAL "base;analysis")
    message(FATAL_ERROR "analysis alone loaded: ${loaded}")
  endif()
  foreach(package glm glfw3 OpenGL TBB Ceres OpenImageIO)
    if(${package}_FOUND)
      message(FATAL_ERROR "analysis alone found ${package}")
    endif()
  endforeach()
endif()

add_executable(fit_consumer fit_consumer.cc)
target_link_libraries(fit_consumer PRIVATE Relief::analysis)
if(TARGET Relief::stimuli)
  add_executable(render_consumer render_consumer.cc)
  target_link_libraries(render_consumer PRIVATE Relief::stimuli)
endif()
