# lcdr::viewer: lcdr-viewer's logic: the scene state built from LCM messages (no network, unit
# tested alone), the log player, the page's commands, and the HTTP + WebSocket server
# (websocketpp on standalone asio, Debian's libwebsocketpp-dev and libasio-dev; found in
# cmake/LcdrDependencies.cmake).
# Where the build puts the page (tools/viewer copies it there); compiled in as --web-root's default.
set(LCDR_VIEWER_WEB_DIR ${CMAKE_BINARY_DIR}/share/lcdr-viewer/web CACHE INTERNAL "lcdr-viewer page in the build tree")

lcdr_add_library(viewer
  SOURCES
    src/run.cpp
    src/scene.cpp
    src/server.cpp
    src/viewer_app.cpp
  DEPS
    lcdr::cli
    lcdr::config
    lcdr::dds_bridge
    lcdr::lcmio
    lcdr::lcmtypes
    lcdr::contract
    lcdr::planning
    lcdr::trajectory
    Eigen3::Eigen
    nlohmann_json::nlohmann_json
    Threads::Threads
  PRIVATE_DEPS
    CLI11::CLI11)
target_include_directories(lcdr_viewer SYSTEM PUBLIC ${LCDR_WEBSOCKETPP_INCLUDE} ${LCDR_ASIO_INCLUDE})
target_compile_definitions(lcdr_viewer PUBLIC ASIO_STANDALONE PRIVATE
  LCDR_DEFAULT_CONFIG="${LCDR_DEFAULT_CONFIG}"
  LCDR_VIEWER_WEB_DIR="${LCDR_VIEWER_WEB_DIR}")

lcdr_add_test(viewer
  SOURCES
    test/scene_test.cpp
    test/server_test.cpp
  DEPS
    lcdr::viewer
    lcdr::test_messages
    lcdr::test_support)
