lcdr_add_executable(sweep SOURCES main.cpp DEPS lcdr::composition lcdr::launch lcdr::report lcdr::runlog lcdr::cli CLI11::CLI11)
target_compile_definitions(lcdr-sweep PRIVATE LCDR_GNUPLOT="${GNUPLOT_EXECUTABLE}")
