# lcdr-spy: lcm-spy (the Java class lcm.spy.Spy) with the project's types jar, on the
# deployment's LCM URL; --check runs SpyCheck.java, the same type resolution without a window.
#
# The paths of java, lcm.jar and jchart2d.jar are found here and compiled in (cache variables,
# so they can be set at configure time; --java, --lcm-jar, --jchart2d-jar override them at run
# time). The project's jars are looked up beside the executable first
# (<bin>/../share/java/, true in the build tree and after `cmake --install`).
find_file(LCDR_JCHART2D_JAR jchart2d.jar PATHS /usr/share/java NO_DEFAULT_PATH)
if(Java_JAVA_EXECUTABLE)
  set(_java ${Java_JAVA_EXECUTABLE})
else()
  set(_java /usr/bin/java)
endif()
set(LCDR_SPY_JAVA ${_java} CACHE FILEPATH "java launcher for lcdr-spy")

if(NOT (Java_FOUND AND Java_JAVAC_EXECUTABLE AND Java_JAR_EXECUTABLE AND LCM_JAR AND LCDR_LCMTYPES_JAR))
  message(STATUS "lcdr-spy: no JDK or no lcm.jar, lcdr-spy is not built")
  return()
endif()
if(NOT LCDR_JCHART2D_JAR)
  message(STATUS "lcdr-spy: jchart2d.jar not found (libjchart2d-java); lcdr-spy needs --jchart2d-jar")
  set(LCDR_JCHART2D_JAR "")
endif()

# SpyCheck.java -> share/java/lcdr_spy_check.jar (Java 11 class files, as for the types jar).
set(_classes ${CMAKE_CURRENT_BINARY_DIR}/spy_check_classes)
set(_check_jar ${CMAKE_BINARY_DIR}/share/java/lcdr_spy_check.jar)
if(Java_VERSION VERSION_GREATER_EQUAL 11)
  set(_javac_target --release 11)
else()
  set(_javac_target "")
endif()
add_custom_command(
  OUTPUT ${_check_jar}
  COMMAND ${CMAKE_COMMAND} -E rm -rf ${_classes}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${_classes} ${CMAKE_BINARY_DIR}/share/java
  COMMAND ${Java_JAVAC_EXECUTABLE} ${_javac_target} -encoding UTF-8 -Xlint:all -Werror
          -cp ${LCM_JAR} -d ${_classes} ${CMAKE_CURRENT_SOURCE_DIR}/SpyCheck.java
  COMMAND ${Java_JAR_EXECUTABLE} cf ${_check_jar} -C ${_classes} lcdrspy
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/SpyCheck.java
  COMMENT "javac SpyCheck.java: share/java/lcdr_spy_check.jar"
  VERBATIM)
add_custom_target(lcdr_spy_check_java ALL DEPENDS ${_check_jar})

lcdr_add_executable(spy SOURCES main.cpp DEPS lcdr::lcmtypes lcdr::cli CLI11::CLI11)
target_compile_definitions(lcdr-spy PRIVATE
  LCDR_SPY_JAVA="${LCDR_SPY_JAVA}"
  LCDR_SPY_LCM_JAR="${LCM_JAR}"
  LCDR_SPY_JCHART2D_JAR="${LCDR_JCHART2D_JAR}"
  LCDR_SPY_TYPES_JAR="${LCDR_LCMTYPES_JAR}"
  LCDR_SPY_CHECK_JAR="${_check_jar}")
add_dependencies(lcdr-spy lcdr_lcmtypes_java lcdr_spy_check_java)
