# examples/: the skirt command-line tool (public C++ wrapper only) and small embedding samples.
find_package(CLI11 REQUIRED)
file(GLOB SKIRT_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cli/*.cpp)
add_executable(skirt_cli ${SKIRT_CLI_SOURCES})
set_target_properties(skirt_cli PROPERTIES OUTPUT_NAME skirt)
target_link_libraries(skirt_cli PRIVATE skirt CLI11::CLI11)

# Minimal embedding samples (C, C++ and Python), run as ctest tests on a tiny dataset and config.
add_executable(skirt_minimal_c ${CMAKE_CURRENT_SOURCE_DIR}/c/minimal.c)
set_target_properties(skirt_minimal_c PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON)
target_link_libraries(skirt_minimal_c PRIVATE skirt)
add_executable(skirt_minimal_cpp ${CMAKE_CURRENT_SOURCE_DIR}/cpp/minimal.cpp)
target_link_libraries(skirt_minimal_cpp PRIVATE skirt)
# Their ctest entries are in tests/CMakeLists.txt (enable_testing() comes after this folder).
