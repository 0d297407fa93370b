cmake_minimum_required(VERSION 3.25)
project(sphereocc VERSION 0.1.0 LANGUAGES CXX
        DESCRIPTION "Spherical-camera 3D scene understanding: geometry, samplers, metrics, SphereOcc")

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

include(cmake/sphereoccDependencies.cmake)
foreach(dependency Eigen3 xsimd Threads ZLIB)
  if(NOT ${dependency}_FOUND)
    message(FATAL_ERROR "sphereocc needs ${dependency}: run scripts/setup")
  endif()
endforeach()

# The library: headers only. Consumers get the include path, C++20 and the
# dependencies; they choose the instruction set (see SPHEREOCC_NATIVE).
add_library(sphereocc INTERFACE)
add_library(sphereocc::sphereocc ALIAS sphereocc)
target_include_directories(sphereocc INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_compile_features(sphereocc INTERFACE cxx_std_20)
target_link_libraries(sphereocc INTERFACE Eigen3::Eigen xsimd Threads::Threads ZLIB::ZLIB)

install(TARGETS sphereocc EXPORT sphereoccTargets)
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
set(sphereocc_cmake_dir ${CMAKE_INSTALL_LIBDIR}/cmake/sphereocc)
install(EXPORT sphereoccTargets NAMESPACE sphereocc:: DESTINATION ${sphereocc_cmake_dir})
configure_package_config_file(cmake/sphereoccConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/sphereoccConfig.cmake INSTALL_DESTINATION ${sphereocc_cmake_dir})
# Header-only: the package does not depend on the consumer's architecture.
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/sphereoccConfigVersion.cmake
  COMPATIBILITY SameMinorVersion ARCH_INDEPENDENT)
install(FILES cmake/sphereoccDependencies.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/sphereoccConfig.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/sphereoccConfigVersion.cmake
        DESTINATION ${sphereocc_cmake_dir})

if(PROJECT_IS_TOP_LEVEL)
  include(cmake/sphereoccDevelopment.cmake)
  enable_testing()
  add_subdirectory(tests)
  add_subdirectory(examples)
  add_subdirectory(apps)
  add_subdirectory(fuzz)
  if(SPHEREOCC_BUILD_BENCHMARKS)
    add_subdirectory(bench)
  endif()
endif()
