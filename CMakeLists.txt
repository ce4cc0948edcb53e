cmake_minimum_required(VERSION 3.25)
project(mfsoil VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

option(MFSOIL_WERROR "Treat compiler warnings as errors (on in CI)" OFF)
option(MFSOIL_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(MFSOIL_NATIVE "Optimise for this machine's CPU (-march=native)" ON)
option(MFSOIL_BUILD_TESTS "Build the GoogleTest suite" ON)
option(MFSOIL_BUILD_BENCH "Build the Google Benchmark cases" ON)

# All dependencies are Debian packages; scripts/install-deps installs them.
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(nanoflann REQUIRED)
find_package(tomlplusplus REQUIRED)
find_package(CLI11 REQUIRED)
find_package(fmt REQUIRED)
find_package(ZLIB REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(Qhull REQUIRED)
# PETSc (petsc-dev, built with OpenMPI, hypre, MUMPS and ML) runs every linear solve: found by its
# pkg-config file, with the MPI it needs (its pkg-config file does not name MPI's headers).
find_package(PkgConfig REQUIRED)
pkg_check_modules(PETSC REQUIRED IMPORTED_TARGET PETSc>=3.18)
set(MPI_CXX_SKIP_MPICXX ON)  # the C API only; OpenMPI's deprecated C++ bindings are not needed
find_package(MPI REQUIRED COMPONENTS CXX)
add_library(MFSOIL::petsc INTERFACE IMPORTED)
target_link_libraries(MFSOIL::petsc INTERFACE PkgConfig::PETSC MPI::MPI_CXX)

add_library(mfsoil_warnings INTERFACE)
target_compile_options(mfsoil_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor
                       -Wold-style-cast -Wcast-align -Woverloaded-virtual -Wnull-dereference
                       # GCC 12 reports false positives of this one inside its own AVX-512 intrinsics (as used by
                       # Eigen with -march=native) and on std::optional; -Wuninitialized stays on.
                       -Wno-maybe-uninitialized)
if(MFSOIL_WERROR)
  target_compile_options(mfsoil_warnings INTERFACE -Werror)
endif()
if(MFSOIL_NATIVE AND NOT MFSOIL_SANITIZE)
  add_compile_options(-march=native)
endif()
if(MFSOIL_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

# Every module is one library, src/<module>/*.cpp, headers beside their sources, included as "module/x.hpp".
# mfsoil_module(name [PUBLIC libs...] [PRIVATE libs...]) builds library mfsoil_<name> from them.
# Every module joins mfsoil_all (src/CMakeLists.txt).
function(mfsoil_module name)
  cmake_parse_arguments(M "" "" "PUBLIC;PRIVATE" ${ARGN})
  file(GLOB sources CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/${name}/*.cpp)
  list(FILTER sources EXCLUDE REGEX "/registration\\.cpp$")  # a scheme's, built by mfsoil_scheme
  if(NOT sources)
    return()
  endif()
  add_library(mfsoil_${name} ${sources})
  target_include_directories(mfsoil_${name} PUBLIC ${PROJECT_SOURCE_DIR}/src)
  target_link_libraries(mfsoil_${name} PUBLIC ${M_PUBLIC} PRIVATE ${M_PRIVATE} mfsoil_warnings)
  set_property(GLOBAL APPEND PROPERTY MFSOIL_MODULES mfsoil_${name})
endfunction()

# mfsoil_scheme(name [PUBLIC libs...] [PRIVATE libs...]): a time-step scheme, the module mfsoil_<name> and
# src/<name>/registration.cpp, which registers the scheme by name (scenario/scheme_registry.hpp) from a
# static initialiser. Nothing calls into that file, so from a static library the linker would leave its
# object out and the scheme would silently not exist. It is therefore an OBJECT library, and every target
# linking mfsoil_<name> (directly or not) gets its object file on the link line through
# $<TARGET_OBJECTS> in mfsoil_<name>'s link interface: an object file named there is always linked, and
# CMake puts it before the libraries, so that its references to the scheme resolve.
function(mfsoil_scheme name)
  cmake_parse_arguments(M "" "" "PUBLIC;PRIVATE" ${ARGN})
  mfsoil_module(${name} PUBLIC ${M_PUBLIC} PRIVATE ${M_PRIVATE})
  add_library(mfsoil_${name}_registration OBJECT ${PROJECT_SOURCE_DIR}/src/${name}/registration.cpp)
  target_link_libraries(mfsoil_${name}_registration PRIVATE ${M_PUBLIC} ${M_PRIVATE} mfsoil_warnings)
  target_link_libraries(mfsoil_${name} INTERFACE $<TARGET_OBJECTS:mfsoil_${name}_registration>)
endfunction()
add_subdirectory(src)

# mfsoil_build_paths(target): MFSOIL_BIN, MFSOIL_SOURCE_DIR and MFSOIL_UMAT_DIR, found at run time
# (tests/build_paths.hpp), so that the compile command is the same in every clone.
function(mfsoil_build_paths target)
  target_compile_options(${target} PRIVATE -include ${PROJECT_SOURCE_DIR}/tests/build_paths.hpp)
  target_compile_definitions(${target} PRIVATE "MFSOIL_BIN=mfsoil::build_paths::bin()"
                                               "MFSOIL_SOURCE_DIR=mfsoil::build_paths::source_dir()"
                                               "MFSOIL_UMAT_DIR=mfsoil::build_paths::umat_dir()")
endfunction()

if(MFSOIL_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
  # mfsoil_module_tests(module [LIBS libs...]): tests/<module>/test_*.cpp as one GoogleTest executable
  # test_<module>, its tests discovered by ctest. Tests find the program in the macro MFSOIL_BIN and the
  # sources in MFSOIL_SOURCE_DIR.
  function(mfsoil_module_tests module)
    cmake_parse_arguments(T "" "" "LIBS" ${ARGN})
    file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
    if(NOT sources)
      return()
    endif()
    set(name test_${module})
    add_executable(${name} ${sources})
    if(TARGET mfsoil_${module})
      list(APPEND T_LIBS mfsoil_${module})
    endif()
    target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest GTest::gtest_main mfsoil_warnings)
    add_dependencies(${name} mfsoil)
    mfsoil_build_paths(${name})
    gtest_discover_tests(${name} WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR} DISCOVERY_TIMEOUT 60)
  endfunction()
  add_subdirectory(tests)
endif()

if(MFSOIL_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
