# Test support: child processes that are always stopped, private LCM URLs, temp dirs.
add_library(lcdr_test_support STATIC src/process.cpp)
add_library(lcdr::test_support ALIAS lcdr_test_support)
target_include_directories(lcdr_test_support PUBLIC include)
target_link_libraries(lcdr_test_support PRIVATE lcdr::launch)
target_compile_definitions(lcdr_test_support PRIVATE LCDR_BINARY_DIR="${PROJECT_BINARY_DIR}")
target_compile_options(lcdr_test_support PRIVATE ${LCDR_WARNINGS})

# The allocation counter (replaces the global operator new of the binary that links it): an
# OBJECT library, so its operator new is always linked in rather than picked from an archive.
add_library(lcdr_test_allocations OBJECT src/allocation_counter.cpp)
add_library(lcdr::test_allocations ALIAS lcdr_test_allocations)
target_include_directories(lcdr_test_allocations PUBLIC include)
target_compile_options(lcdr_test_allocations PRIVATE ${LCDR_WARNINGS})

# Valid messages as the stack's publishers send them (lcdr/testing/messages.h).
add_library(lcdr_test_messages STATIC src/messages.cpp)
add_library(lcdr::test_messages ALIAS lcdr_test_messages)
target_include_directories(lcdr_test_messages PUBLIC include)
target_link_libraries(lcdr_test_messages PUBLIC lcdr::lcmtypes lcdr::model)
target_compile_options(lcdr_test_messages PRIVATE ${LCDR_WARNINGS})

# Random points in the workspace box (lcdr/testing/workspace.h), header only.
add_library(lcdr_test_workspace INTERFACE)
add_library(lcdr::test_workspace ALIAS lcdr_test_workspace)
target_include_directories(lcdr_test_workspace INTERFACE include)
target_link_libraries(lcdr_test_workspace INTERFACE lcdr::config)
