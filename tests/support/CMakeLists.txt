# Test support: child processes that are always stopped, private LCM URLs, temp dirs.
add_library(lcdr_test_support STATIC src/process.cpp)
add_library(lcdr::test_support ALIAS lcdr_test_support)
target_include_directories(lcdr_test_support PUBLIC include)
target_compile_definitions(lcdr_test_support PRIVATE LCDR_BINARY_DIR="${PROJECT_BINARY_DIR}")
target_compile_options(lcdr_test_support PRIVATE ${LCDR_WARNINGS})
