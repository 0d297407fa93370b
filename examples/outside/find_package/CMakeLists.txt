# A program of your own using an installed sphereocc:
#   cmake -S . -B build -DCMAKE_PREFIX_PATH=<where sphereocc is installed>
cmake_minimum_required(VERSION 3.25)
project(quickstart LANGUAGES CXX)
find_package(sphereocc 0.1 CONFIG REQUIRED)
add_executable(quickstart quickstart.cpp)
target_link_libraries(quickstart PRIVATE sphereocc::sphereocc)
