# lcdr::report: lcdr-report's logic (gnuplot PNGs, metrics.json, report.md from a run log).
lcdr_add_library(report
  SOURCES
    src/report.cpp
  DEPS
    lcdr::runlog)
target_compile_definitions(lcdr_report PRIVATE LCDR_GNUPLOT="${GNUPLOT_EXECUTABLE}")

lcdr_add_test(report SOURCES test/report_test.cpp DEPS lcdr::report)
