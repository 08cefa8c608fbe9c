cmake_minimum_required(VERSION 3.22)
project(wiser VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
# Every library is also linked into the Python extension (python/), a shared
# object: position-independent code throughout.
set(CMAKE_POSITION_INDEPENDENT_CODE ON)

if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
# Debian's Simbody is built without NDEBUG and its headers change layout under
# NDEBUG (StateImpl.h): compiling our code with -DNDEBUG breaks the ABI. Keep
# assertions' macro undefined everywhere; EIGEN_NO_DEBUG keeps Eigen fast.
set(CMAKE_CXX_FLAGS_RELEASE "-O2")
set(CMAKE_CXX_FLAGS_RELWITHDEBINFO "-O2 -g")
add_compile_definitions(EIGEN_NO_DEBUG)
add_compile_options(-Wall -Wextra -Wno-unused-parameter)
option(WISER_FUZZ "build the libFuzzer targets of tests/fuzz (needs clang; see scripts/fuzz.sh)" OFF)

find_package(Simbody REQUIRED)
find_package(urdfdom REQUIRED)
find_package(Eigen3 REQUIRED NO_MODULE)
# Debian's small OpenCV module packages (libopencv-core-dev, ...) ship no CMake
# config (only the 654 MiB libopencv-dev does): import the modules directly.
find_path(OPENCV_INCLUDE_DIR opencv2/core.hpp PATH_SUFFIXES opencv4 REQUIRED)
foreach(module core imgproc imgcodecs videoio)
  find_library(OPENCV_${module}_LIBRARY opencv_${module} REQUIRED)
  add_library(opencv::${module} UNKNOWN IMPORTED)
  set_target_properties(opencv::${module} PROPERTIES
    IMPORTED_LOCATION ${OPENCV_${module}_LIBRARY}
    INTERFACE_INCLUDE_DIRECTORIES ${OPENCV_INCLUDE_DIR})
endforeach()
find_package(nlohmann_json REQUIRED)
find_package(Boost 1.74 REQUIRED)
find_package(msgpack REQUIRED CONFIG)  # Debian's libmsgpack-cxx-dev: target msgpackc-cxx
find_package(Threads REQUIRED)
find_package(OpenSSL REQUIRED COMPONENTS Crypto)  # SHA-256 of policy identities
# PCL: only the header folder and the two libraries the point cloud needs.
# PCL's pkg-config files put the OpenMPI HDF5 headers on the include path,
# which clash with the serial HDF5 the demonstration files use.
find_path(PCL_INCLUDE_DIR pcl/filters/voxel_grid.h PATH_SUFFIXES pcl-1.13 REQUIRED)
foreach(module common filters)
  find_library(PCL_${module}_LIBRARY pcl_${module} REQUIRED)
  add_library(pcl::${module} UNKNOWN IMPORTED)
  set_target_properties(pcl::${module} PROPERTIES
    IMPORTED_LOCATION ${PCL_${module}_LIBRARY}
    INTERFACE_INCLUDE_DIRECTORIES ${PCL_INCLUDE_DIR})
endforeach()
find_package(yaml-cpp REQUIRED)
find_package(Freetype REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(OSMESA REQUIRED IMPORTED_TARGET osmesa)
pkg_check_modules(HDF5 REQUIRED IMPORTED_TARGET hdf5-serial)
pkg_check_modules(DEFLATE REQUIRED IMPORTED_TARGET libdeflate)

# Headers are found from the source root (#include "scenes/world.h"), but each
# target sees only its own headers and those of the libraries it links
# (cmake/wiser_headers.cmake): CMake enforces the dependency order.
include(cmake/wiser_headers.cmake)

add_subdirectory(common)
add_subdirectory(runs)
add_subdirectory(scenes)
add_subdirectory(tasks)
add_subdirectory(datasets)
add_subdirectory(policies)
add_subdirectory(reports)
add_subdirectory(benchmark)
add_subdirectory(python)

enable_testing()
add_subdirectory(tests)
