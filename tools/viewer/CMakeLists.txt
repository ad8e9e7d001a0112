# lcdr-viewer (logic in libs/viewer) and its page: web/ (index.html, viewer.js, style.css) and
# three.js from web/node_modules (npm ci by scripts/setup, pinned in web/package-lock.json),
# copied into build/share/lcdr-viewer/web, from where the viewer serves them: nothing is fetched
# at run time.
lcdr_add_executable(viewer SOURCES main.cpp DEPS lcdr::viewer)

set(_web ${CMAKE_CURRENT_SOURCE_DIR}/web)
set(_three ${_web}/node_modules/three)
set(_page_files index.html style.css viewer.js)
set(_outputs "")
set(_commands "")
foreach(_f IN LISTS _page_files)
  list(APPEND _outputs ${LCDR_VIEWER_WEB_DIR}/${_f})
  list(APPEND _commands COMMAND ${CMAKE_COMMAND} -E copy_if_different ${_web}/${_f} ${LCDR_VIEWER_WEB_DIR}/${_f})
endforeach()
set(_three_files
  build/three.module.js
  examples/jsm/controls/OrbitControls.js)
if(NOT EXISTS ${_three}/build/three.module.js)
  message(WARNING "lcdr-viewer: ${_three} is missing: run scripts/setup (npm ci in tools/viewer/web); the page cannot load")
else()
  foreach(_f IN LISTS _three_files)
    get_filename_component(_name ${_f} NAME)
    list(APPEND _outputs ${LCDR_VIEWER_WEB_DIR}/three/${_name})
    list(APPEND _commands COMMAND ${CMAKE_COMMAND} -E copy_if_different ${_three}/${_f} ${LCDR_VIEWER_WEB_DIR}/three/${_name})
  endforeach()
  list(APPEND _commands COMMAND ${CMAKE_COMMAND} -E copy_if_different ${_three}/LICENSE ${LCDR_VIEWER_WEB_DIR}/three/LICENSE)
endif()
list(TRANSFORM _page_files PREPEND ${_web}/ OUTPUT_VARIABLE _page_sources)
add_custom_command(
  OUTPUT ${_outputs}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${LCDR_VIEWER_WEB_DIR}/three
  ${_commands}
  DEPENDS ${_page_sources} ${_web}/package-lock.json
  COMMENT "lcdr-viewer page -> ${LCDR_VIEWER_WEB_DIR}"
  VERBATIM)
add_custom_target(lcdr-viewer-web ALL DEPENDS ${_outputs})
add_dependencies(lcdr-viewer lcdr-viewer-web)
