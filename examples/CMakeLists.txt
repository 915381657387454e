# examples/: the skirt command-line tool (public C++ wrapper only) and small embedding samples.
find_package(CLI11 REQUIRED)
file(GLOB SKIRT_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cli/*.cpp)
add_executable(skirt_cli ${SKIRT_CLI_SOURCES})
set_target_properties(skirt_cli PROPERTIES OUTPUT_NAME skirt)
target_link_libraries(skirt_cli PRIVATE skirt CLI11::CLI11)
