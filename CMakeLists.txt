# The compiled engine: one extension module, anisonav._engine, built by scikit-build-core.
cmake_minimum_required(VERSION 3.18)
project(anisonav_engine LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "" FORCE)
endif()

find_package(Python 3.10 COMPONENTS Interpreter Development.Module REQUIRED)
execute_process(
  COMMAND "${Python_EXECUTABLE}" -m nanobind --cmake_dir
  OUTPUT_STRIP_TRAILING_WHITESPACE OUTPUT_VARIABLE nanobind_ROOT)
find_package(nanobind CONFIG REQUIRED)

# Every .cpp under engine/ belongs to the module; each concern registers its own bindings.
file(GLOB_RECURSE ENGINE_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/engine/*.cpp")

# NOMINSIZE: nanobind would otherwise build the module with -Os; the kernels want -O3.
nanobind_add_module(_engine NOMINSIZE ${ENGINE_SOURCES})
target_include_directories(_engine PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}/engine")

# IEEE semantics, so that results do not depend on the compiler's or the CPU's choices: no
# fast-math, no fused multiply-add contraction, and a portable baseline (never -march=native),
# so that one wheel runs on, and gives the same numbers on, any CPU of its architecture.
# -fno-math-errno changes no result (errno is never read): it lets a square root be one
# instruction, and loops with one vectorise.
target_compile_options(_engine PRIVATE -O3 -ffp-contract=off -fno-fast-math -fno-math-errno)
if(CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64|amd64)$")
  include(CheckCXXCompilerFlag)
  check_cxx_compiler_flag("-march=x86-64-v2" HAVE_X86_64_V2)
  if(HAVE_X86_64_V2)
    target_compile_options(_engine PRIVATE -march=x86-64-v2 -mtune=generic)
  endif()
endif()

find_package(Threads REQUIRED)
target_link_libraries(_engine PRIVATE Threads::Threads)

install(TARGETS _engine LIBRARY DESTINATION anisonav)
