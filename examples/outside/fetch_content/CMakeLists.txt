# A program of your own that builds sphereocc along with it: FetchContent
# gets it from a git repository (-DSPHEREOCC_GIT_REPOSITORY=<url>
# [-DSPHEREOCC_GIT_TAG=<tag>]) or, with
# -DFETCHCONTENT_SOURCE_DIR_SPHEREOCC=<path>, takes a checkout as it is.
# A copy inside your own tree needs only add_subdirectory(<path>) instead.
# Either way sphereocc is not the top-level project, so its tests, examples
# and tools are not built.
cmake_minimum_required(VERSION 3.25)
project(quickstart_fetch_content LANGUAGES CXX)

set(SPHEREOCC_GIT_REPOSITORY "" CACHE STRING "git URL of sphereocc")
set(SPHEREOCC_GIT_TAG main CACHE STRING "tag, branch or commit of sphereocc")
if(NOT SPHEREOCC_GIT_REPOSITORY AND NOT FETCHCONTENT_SOURCE_DIR_SPHEREOCC)
  message(FATAL_ERROR "set SPHEREOCC_GIT_REPOSITORY or FETCHCONTENT_SOURCE_DIR_SPHEREOCC")
endif()
include(FetchContent)
FetchContent_Declare(sphereocc GIT_REPOSITORY ${SPHEREOCC_GIT_REPOSITORY} GIT_TAG ${SPHEREOCC_GIT_TAG})
FetchContent_MakeAvailable(sphereocc)

add_executable(quickstart ../find_package/quickstart.cpp)
target_link_libraries(quickstart PRIVATE sphereocc::sphereocc)
