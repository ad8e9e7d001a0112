# Finds every third-party dependency once, as imported targets.
# All of them come from Debian bookworm packages (scripts/setup installs them).

find_package(PkgConfig REQUIRED)
find_package(Threads REQUIRED)

# LCM 1.3.1 ships no CMake package: pkg-config it (needs libglib2.0-dev).
pkg_check_modules(LCM REQUIRED IMPORTED_TARGET lcm)
find_program(LCM_GEN_EXECUTABLE lcm-gen REQUIRED)
find_program(LCM_LOGGER_EXECUTABLE lcm-logger REQUIRED)   # lcdr-run records every run
find_program(LCM_LOGPLAYER_EXECUTABLE lcm-logplayer REQUIRED)
find_program(GNUPLOT_EXECUTABLE gnuplot REQUIRED)                # lcdr-report draws its plots with it
find_file(LCM_JAR lcm.jar PATHS /usr/share/java NO_DEFAULT_PATH)

# ODE (double precision in Debian: ode/precision.h defines dDOUBLE) has no CMake package.
pkg_check_modules(ODE REQUIRED IMPORTED_TARGET ode)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(Ceres 2.1 REQUIRED)   # Ceres::ceres, lcdr_estimation only (autodiff in one TU)
find_package(yaml-cpp REQUIRED)
find_package(CLI11 REQUIRED)
find_package(GTest REQUIRED)
# DDS bridge: Fast DDS 2.9 (targets fastrtps, fastcdr) and its IDL generator (Java).
find_package(fastcdr REQUIRED)
find_package(fastrtps 2.9 REQUIRED)
find_program(FASTDDSGEN_EXECUTABLE fastddsgen REQUIRED)
find_package(benchmark REQUIRED)
# Benchmark baseline only (SLSQP, the fmincon analogue). Debian ships the C and
# the C++ flavours; either provides the C API we use.
find_package(NLopt REQUIRED)
# lcdr-viewer: JSON, and HTTP + WebSocket (websocketpp on standalone asio, header-only).
find_package(nlohmann_json 3 REQUIRED)
find_path(LCDR_WEBSOCKETPP_INCLUDE websocketpp/server.hpp REQUIRED)
find_path(LCDR_ASIO_INCLUDE asio.hpp REQUIRED)
if(TARGET NLopt::nlopt_cxx)
  set(LCDR_NLOPT_TARGET NLopt::nlopt_cxx)
else()
  set(LCDR_NLOPT_TARGET NLopt::nlopt)
endif()

# Java is optional: without a JDK the lcm-spy jar is not built.
find_package(Java COMPONENTS Development)
