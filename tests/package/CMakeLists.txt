# tests/package: a separate CMake project that consumes an installed skirt the way a host application
# would: find_package(skirt) and the imported target skirt::skirt (run by tests/package/run.sh).
cmake_minimum_required(VERSION 3.16)
project(skirt_package_test LANGUAGES C CXX)
find_package(skirt 0.1 REQUIRED CONFIG)
if(TARGET skirt_core OR TARGET skirt::skirt_core)
  message(FATAL_ERROR "the installed package exposes skirt_core")
endif()
add_executable(consumer_cpp consumer.cpp)
target_compile_features(consumer_cpp PRIVATE cxx_std_17)
target_link_libraries(consumer_cpp PRIVATE skirt::skirt)
add_executable(consumer_c consumer.c)
target_link_libraries(consumer_c PRIVATE skirt::skirt)
