# offsetik's compiled kernel: a C++17 library with no Python in it (src/kernel), the one
# binding file that makes it offsetik._core, and the kernel's own C++ tests.
cmake_minimum_required(VERSION 3.18...3.31)
project(offsetik LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

option(OFFSETIK_PYTHON "Build the Python extension offsetik._core" ON)
option(OFFSETIK_TESTS "Build the kernel's C++ tests (ctest)" OFF)
option(OFFSETIK_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)

if(OFFSETIK_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer -g)
  add_link_options(-fsanitize=address,undefined)
endif()

add_library(offsetik_kernel STATIC
  src/kernel/linalg.cpp
  src/kernel/arm.cpp
  src/kernel/seed.cpp
  src/kernel/newton.cpp
  src/kernel/solve.cpp
  src/kernel/all.cpp
  src/kernel/scan.cpp
  src/kernel/dense.cpp
  src/kernel/general.cpp
  src/kernel/model.cpp
  src/kernel/pieper.cpp
  src/kernel/diagnose.cpp
  src/kernel/three_parallel.cpp
)
target_include_directories(offsetik_kernel PUBLIC src/kernel/include)
set_target_properties(offsetik_kernel PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_compile_options(offsetik_kernel PRIVATE -Wall -Wextra -Wpedantic -Wshadow)

if(OFFSETIK_PYTHON)
  find_package(Python 3.10 REQUIRED COMPONENTS Interpreter Development.Module)
  find_package(nanobind CONFIG REQUIRED)
  nanobind_add_module(_core NB_STATIC src/kernel/bindings.cpp)
  target_link_libraries(_core PRIVATE offsetik_kernel)
  target_compile_options(_core PRIVATE -Wall -Wextra)
  install(TARGETS _core LIBRARY DESTINATION offsetik)
  # typing stubs of offsetik._core, written by nanobind's stubgen from the module just built
  # (it imports the module; numpy is not needed), installed next to it (PEP 561: the
  # package's py.typed marker is src/offsetik/py.typed)
  nanobind_add_stub(_core_stub
    MODULE _core
    OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/_core.pyi
    PYTHON_PATH $<TARGET_FILE_DIR:_core>
    PATTERN_FILE ${CMAKE_CURRENT_SOURCE_DIR}/src/kernel/stubgen.patterns
    DEPENDS _core src/kernel/stubgen.patterns)
  install(FILES ${CMAKE_CURRENT_BINARY_DIR}/_core.pyi DESTINATION offsetik)
  # the bundled robots ship inside the package (offsetik/robots); a source checkout reads
  # the top-level robots/ folder instead (offsetik.bundled.robots_dir)
  install(DIRECTORY robots/ DESTINATION offsetik/robots)
endif()

if(OFFSETIK_TESTS)
  enable_testing()
  add_executable(kernel_tests src/kernel/tests/test_kernel.cpp)
  target_link_libraries(kernel_tests PRIVATE offsetik_kernel)
  target_compile_options(kernel_tests PRIVATE -Wall -Wextra)
  add_test(NAME kernel_tests COMMAND kernel_tests)
endif()
